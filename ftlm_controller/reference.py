"""Reference trajectories theta_d(t), theta_d'(t), theta_d''(t) per joint.

The paper's simulation uses square references (15 deg, 10 deg) and assumes a
smooth reference with bounded first and second derivatives (Assumption 1). It
does not state the square wave's period: the default 10 s is the vendor lab's
0.1 Hz, a choice of ours.

Waveforms (parameter ``waveform_i``):

* 0 ``square`` (default): unipolar, levels ``offset`` and ``offset + amplitude``.
  With s = t - phase: theta_d = offset for s < 0; for s >= 0 each period starts with
  a rise to the high level at the start of the period and a fall back at
  period/2. So the reference starts at ``offset`` (0 by default: a zero initial
  state is inside the barrier). Each transition is a quintic minimum-jerk blend
  x(u) = 10u^3 - 15u^4 + 6u^5, u = (time since edge)/T, so position, velocity and
  acceleration are continuous, and bounded by 15/8 |A|/T and 10/sqrt(3) |A|/T^2.
* 1 ``step``: offset until t = phase, then one blend to offset + amplitude.
* 2 ``sine``: offset + amplitude sin(2 pi (t - phase)/period), exact derivatives.
  The velocity/acceleration limits are not applied to the sine (they are only
  used to size the blends).

Blend duration T = transition_time_i if > 0, else the shortest duration meeting
the limits: T = max(15/8 |A| / max_velocity, sqrt(10/sqrt(3) |A| / max_acceleration)).
Default limits are the vendor's (stage 1: 2.35 rad/s, 4.45 rad/s^2; stage 2:
2 rad/s, 5 rad/s^2). Square waves require T <= period/2.

Parameter names (contract, FMU parameters): waveform_i, amplitude_i [rad], period_i [s],
phase_i [s], offset_i [rad], max_velocity_i [rad/s], max_acceleration_i [rad/s^2],
transition_time_i [s] (0 = derive from the limits).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

__all__ = [
    "SQUARE", "STEP", "SINE",
    "ReferenceError", "ReferenceParams", "ReferenceGenerator",
    "QUINTIC_PEAK_VELOCITY", "QUINTIC_PEAK_ACCELERATION",
    "quintic_blend", "blend_duration", "evaluate",
]

SQUARE, STEP, SINE = 0, 1, 2
QUINTIC_PEAK_VELOCITY = 15.0 / 8.0                 # max of 30u^2 - 60u^3 + 30u^4 (u = 1/2)
QUINTIC_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)  # max of 60u - 180u^2 + 120u^3 (u = (3 - sqrt3)/6)


class ReferenceError(ValueError):
    """A reference parameter is unknown or invalid (the message names it)."""


def quintic_blend(u: float) -> tuple[float, float, float]:
    """Minimum-jerk blend s(u) = 10u^3 - 15u^4 + 6u^5 and its u-derivatives, u clipped to [0, 1]."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    u2 = u * u
    s = u2 * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = u2 * (30.0 + u * (-60.0 + 30.0 * u))
    dds = u * (60.0 + u * (-180.0 + 120.0 * u))
    return s, ds, dds


def blend_duration(amplitude: float, max_velocity: float, max_acceleration: float) -> float:
    """Shortest quintic blend over |amplitude| meeting both limits."""
    a = abs(amplitude)
    return max(QUINTIC_PEAK_VELOCITY * a / max_velocity,
               math.sqrt(QUINTIC_PEAK_ACCELERATION * a / max_acceleration))


@dataclass(frozen=True)
class ReferenceParams:
    """Per-joint reference parameters (defaults: 15 deg / 10 deg square waves, 10 s period)."""

    waveform_1: int = SQUARE
    waveform_2: int = SQUARE
    amplitude_1: float = math.radians(15.0)
    amplitude_2: float = math.radians(10.0)
    period_1: float = 10.0
    period_2: float = 10.0
    phase_1: float = 0.0
    phase_2: float = 0.0
    offset_1: float = 0.0
    offset_2: float = 0.0
    max_velocity_1: float = 2.35
    max_velocity_2: float = 2.0
    max_acceleration_1: float = 4.45
    max_acceleration_2: float = 5.0
    transition_time_1: float = 0.0
    transition_time_2: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            name, value = f.name, getattr(self, f.name)
            if isinstance(value, bool):
                raise ReferenceError(f"{name} = {value!r}: must be a number, not a bool")
            if name.startswith("waveform"):
                if value not in (SQUARE, STEP, SINE):
                    raise ReferenceError(f"{name} = {value!r}: must be 0 (square), 1 (step) or 2 (sine)")
                object.__setattr__(self, name, int(value))
                continue
            try:
                fv = float(value)
            except (TypeError, ValueError):
                raise ReferenceError(f"{name} = {value!r}: must be a real number") from None
            if not math.isfinite(fv):
                raise ReferenceError(f"{name} = {value!r}: must be finite")
            base = name.rsplit("_", 1)[0]
            if base in ("period", "max_velocity", "max_acceleration") and not fv > 0:
                raise ReferenceError(f"{name} = {value!r}: must be > 0")
            if base == "transition_time" and not fv >= 0:
                raise ReferenceError(f"{name} = {value!r}: must be >= 0 (0 = derive from the limits)")
            object.__setattr__(self, name, fv)
        for j in (1, 2):
            if getattr(self, f"waveform_{j}") == SQUARE:
                T = self.transition_duration(j)
                P = getattr(self, f"period_{j}")
                if T > 0.5 * P:
                    raise ReferenceError(
                        f"period_{j} = {P!r}: a square wave needs period/2 >= transition time {T:.6g} s "
                        f"(from amplitude_{j}, max_velocity_{j}, max_acceleration_{j} or transition_time_{j})")

    def transition_duration(self, joint: int) -> float:
        """Blend duration T of joint 1 or 2 [s] (0 for a zero amplitude)."""
        T = getattr(self, f"transition_time_{joint}")
        A = getattr(self, f"amplitude_{joint}")
        if A == 0.0:
            return 0.0
        if T > 0.0:
            return T
        return blend_duration(A, getattr(self, f"max_velocity_{joint}"),
                              getattr(self, f"max_acceleration_{joint}"))

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: "ReferenceParams | None" = None) -> "ReferenceParams":
        """From ``name -> value``; unknown names raise ReferenceError naming them."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = [k for k in values if k not in names]
        if unknown:
            raise ReferenceError(f"unknown reference parameter(s): {', '.join(map(str, unknown))}")
        return dataclasses.replace(base if base is not None else cls(), **dict(values))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _joint(t, waveform, A, P, phase, offset, T):
    s = t - phase
    if waveform == SINE:
        w = 2.0 * math.pi / P
        x = w * s
        sn, cs = math.sin(x), math.cos(x)
        return offset + A * sn, A * w * cs, -A * w * w * sn
    if A == 0.0 or s <= 0.0:
        return offset, 0.0, 0.0
    if waveform == STEP:
        u = s / T
        b, db, ddb = quintic_blend(u)
        return offset + A * b, A * db / T, A * ddb / (T * T)
    # square
    c = math.fmod(s, P)
    half = 0.5 * P
    if c < half:
        b, db, ddb = quintic_blend(c / T)
        return offset + A * b, A * db / T, A * ddb / (T * T)
    b, db, ddb = quintic_blend((c - half) / T)
    return offset + A - A * b, -A * db / T, -A * ddb / (T * T)


class ReferenceGenerator:
    """``evaluate(t) -> (position(2), velocity(2), acceleration(2))`` in rad, rad/s, rad/s^2."""

    def __init__(self, params: ReferenceParams | None = None) -> None:
        self.params = params if params is not None else ReferenceParams()
        p = self.params
        self._args = tuple(
            (getattr(p, f"waveform_{j}"), getattr(p, f"amplitude_{j}"), getattr(p, f"period_{j}"),
             getattr(p, f"phase_{j}"), getattr(p, f"offset_{j}"), p.transition_duration(j))
            for j in (1, 2))

    @property
    def transition_durations(self) -> tuple[float, float]:
        return (self._args[0][5], self._args[1][5])

    def evaluate_scalars(self, t: float):
        """Tuples ((th1, th2), (dth1, dth2), (ddth1, ddth2)) without numpy (fast path)."""
        t = float(t)
        a = _joint(t, *self._args[0])
        b = _joint(t, *self._args[1])
        return (a[0], b[0]), (a[1], b[1]), (a[2], b[2])

    def evaluate(self, t: float):
        """(position, velocity, acceleration), each a numpy array of shape (2,)."""
        p, v, a = self.evaluate_scalars(t)
        return np.array(p), np.array(v), np.array(a)


def evaluate(t: float, params: ReferenceParams | None = None):
    """Module-level convenience: ReferenceGenerator(params).evaluate(t)."""
    return ReferenceGenerator(params).evaluate(t)
