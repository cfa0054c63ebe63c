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

Input shaping (on by default: ZVD on mode 1 cascaded with ZV on mode 2, both joints, at the
default plant's clamped-hub modes): each joint's reference can be passed through
an input shaper (Singer & Seering 1990; Singhose et al. 1994) for one or two
vibration modes, cascaded. A shaper is a sequence of impulses (A_k, t_k) with
sum A_k = 1; the shaped reference is the sum of time-shifted, weighted copies
of the smooth reference above, and so are its derivatives:

    theta_s(t) = sum_k A_k theta_d(t - t_k),   theta_s' = sum_k A_k theta_d'(t - t_k),
    theta_s'' = sum_k A_k theta_d''(t - t_k)

(exact: no numerical differentiation; the amplitudes are positive, so the
shaped reference keeps the velocity and acceleration limits). Per mode m = 1, 2
and joint i: mode{m}_shaper_i (0 none, 1 ZV, 2 ZVD, 3 EI), mode{m}_omega_i
[rad/s] and mode{m}_zeta_i [1], the mode's natural frequency and damping ratio
(defaults: the clamped-hub modes of the default plant, DEFAULT_PLANT_MODES,
ftlm_plant.clamped_hub_modes), ei_tolerance_i [1], the EI shaper's residual
vibration at its design mode. Impulse amplitudes and times: :func:`shaper_impulses`
and docs/controller.md, "Input shaping".

Parameter names (contract, FMU parameters): waveform_i, amplitude_i [rad], period_i [s],
phase_i [s], offset_i [rad], max_velocity_i [rad/s], max_acceleration_i [rad/s^2],
transition_time_i [s] (0 = derive from the limits), mode1_shaper_i, mode1_omega_i [rad/s],
mode1_zeta_i, mode2_shaper_i, mode2_omega_i [rad/s], mode2_zeta_i, ei_tolerance_i.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

__all__ = [
    "SQUARE", "STEP", "SINE",
    "NO_SHAPER", "ZV", "ZVD", "EI", "SHAPER_NAMES", "UNSHAPED", "DEFAULT_PLANT_MODES", "DEFAULT_EI_TOLERANCE",
    "ReferenceError", "ReferenceParams", "ReferenceGenerator",
    "QUINTIC_PEAK_VELOCITY", "QUINTIC_PEAK_ACCELERATION",
    "quintic_blend", "blend_duration", "evaluate",
    "shaper_impulses", "cascade", "residual_vibration", "shaper_parameters",
]

SQUARE, STEP, SINE = 0, 1, 2
NO_SHAPER, ZV, ZVD, EI = 0, 1, 2, 3
SHAPER_NAMES = {NO_SHAPER: "none", ZV: "ZV", ZVD: "ZVD", EI: "EI"}

# (omega_n [rad/s], zeta) of the two clamped-hub modes of the default plant:
# ftlm_plant.clamped_hub_modes(PlantParameters()), written with 16 significant
# digits (the precision of pythonfmu's modelDescription start values, so the
# FMU's default is the float its modelDescription states). This package does
# not import ftlm_plant (nor does the Reference FMU ship it); a test checks these
# against the plant, so a change of the plant's defaults shows up there.
DEFAULT_PLANT_MODES = ((8.291246566906112, 0.02583208753542066),
                       (18.54620708194977, 0.2597287714799151))
DEFAULT_EI_TOLERANCE = 0.05   # 5 %: Singhose's usual choice
# the shaper selectors switched off (ReferenceParams.plain, the unshaped parameter sets)
UNSHAPED = {f"mode{m}_shaper_{j}": NO_SHAPER for m in (1, 2) for j in (1, 2)}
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
    """Per-joint reference parameters (defaults: 15 deg / 10 deg square waves, 10 s period, shaped
    by ZVD on the default plant's first clamped-hub mode cascaded with ZV on its second).

    The shaper is on by default because the FMUs' start values are what every importer runs
    (most apply no SSP parameter binding): the controllers' default loop is designed and scored
    on this shaped reference (docs/ssp.md, "Which set FTLM.ssp binds"). ``plain()`` is the same
    reference with the shapers off."""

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
    # input shaping (default: ZVD on mode 1 x ZV on mode 2): per mode m = 1, 2 and joint i
    mode1_shaper_1: int = ZVD
    mode1_shaper_2: int = ZVD
    mode1_omega_1: float = DEFAULT_PLANT_MODES[0][0]
    mode1_omega_2: float = DEFAULT_PLANT_MODES[0][0]
    mode1_zeta_1: float = DEFAULT_PLANT_MODES[0][1]
    mode1_zeta_2: float = DEFAULT_PLANT_MODES[0][1]
    mode2_shaper_1: int = ZV
    mode2_shaper_2: int = ZV
    mode2_omega_1: float = DEFAULT_PLANT_MODES[1][0]
    mode2_omega_2: float = DEFAULT_PLANT_MODES[1][0]
    mode2_zeta_1: float = DEFAULT_PLANT_MODES[1][1]
    mode2_zeta_2: float = DEFAULT_PLANT_MODES[1][1]
    ei_tolerance_1: float = DEFAULT_EI_TOLERANCE
    ei_tolerance_2: float = DEFAULT_EI_TOLERANCE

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
            if "_shaper_" in name:
                if value not in SHAPER_NAMES:
                    raise ReferenceError(f"{name} = {value!r}: must be 0 (none), 1 (ZV), 2 (ZVD) or 3 (EI)")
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
            # the shaper's mode is checked even when the shaper is off: a bad value is a mistake either way
            if base in ("mode1_omega", "mode2_omega") and not fv > 0:
                raise ReferenceError(f"{name} = {value!r}: must be > 0 (natural frequency in rad/s)")
            if base in ("mode1_zeta", "mode2_zeta") and not 0.0 <= fv < 1.0:
                raise ReferenceError(f"{name} = {value!r}: must be in [0, 1) (an underdamped mode)")
            if base == "ei_tolerance" and not 0.0 <= fv < 1.0:
                raise ReferenceError(f"{name} = {value!r}: must be in [0, 1) (residual vibration fraction)")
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

    def shaper(self, joint: int):
        """Impulses ((A_k, t_k), ...) of joint 1 or 2's shaper (its modes cascaded), or None if unshaped."""
        stages = []
        for mode in (1, 2):
            kind = getattr(self, f"mode{mode}_shaper_{joint}")
            if kind != NO_SHAPER:
                stages.append(shaper_impulses(kind, getattr(self, f"mode{mode}_omega_{joint}"),
                                              getattr(self, f"mode{mode}_zeta_{joint}"),
                                              getattr(self, f"ei_tolerance_{joint}")))
        return cascade(*stages) if stages else None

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

    @classmethod
    def plain(cls, **values) -> "ReferenceParams":
        """The default reference with both shapers off on both joints (the unshaped command),
        ``values`` on top."""
        return cls(**{**UNSHAPED, **values})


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


def _shaped_joint(t, args, impulses):
    # sum_k A_k r(t - t_k) for position, velocity and acceleration alike (the
    # native ReferenceNative does the same operations in the same order)
    p = v = a = 0.0
    for amplitude, delay in impulses:
        x, dx, ddx = _joint(t - delay, *args)
        p += amplitude * x
        v += amplitude * dx
        a += amplitude * ddx
    return p, v, a


class ReferenceGenerator:
    """``evaluate(t) -> (position(2), velocity(2), acceleration(2))`` in rad, rad/s, rad/s^2."""

    def __init__(self, params: ReferenceParams | None = None) -> None:
        self.params = params if params is not None else ReferenceParams()
        p = self.params
        self._args = tuple(
            (getattr(p, f"waveform_{j}"), getattr(p, f"amplitude_{j}"), getattr(p, f"period_{j}"),
             getattr(p, f"phase_{j}"), getattr(p, f"offset_{j}"), p.transition_duration(j))
            for j in (1, 2))
        self._shapers = (p.shaper(1), p.shaper(2))

    @property
    def transition_durations(self) -> tuple[float, float]:
        return (self._args[0][5], self._args[1][5])

    @property
    def shapers(self):
        """Per joint, the shaper's impulses ((A_k, t_k), ...) or None (unshaped)."""
        return self._shapers

    @property
    def shaper_durations(self) -> tuple[float, float]:
        """Per joint, the time of the shaper's last impulse [s] (0 unshaped): how much later
        the shaped reference completes a transition than the unshaped one."""
        return tuple(0.0 if s is None else max(t for _, t in s) for s in self._shapers)

    def evaluate_scalars(self, t: float):
        """Tuples ((th1, th2), (dth1, dth2), (ddth1, ddth2)) without numpy (fast path)."""
        t = float(t)
        s1, s2 = self._shapers
        a = _joint(t, *self._args[0]) if s1 is None else _shaped_joint(t, self._args[0], s1)
        b = _joint(t, *self._args[1]) if s2 is None else _shaped_joint(t, self._args[1], s2)
        return (a[0], b[0]), (a[1], b[1]), (a[2], b[2])

    def evaluate(self, t: float):
        """(position, velocity, acceleration), each a numpy array of shape (2,)."""
        p, v, a = self.evaluate_scalars(t)
        return np.array(p), np.array(v), np.array(a)


def evaluate(t: float, params: ReferenceParams | None = None):
    """Module-level convenience: ReferenceGenerator(params).evaluate(t)."""
    return ReferenceGenerator(params).evaluate(t)


# ---------------------------------------------------------------- input shaping

def shaper_impulses(shaper: int, omega: float, zeta: float, ei_tolerance: float = DEFAULT_EI_TOLERANCE):
    """Impulses ((A_1, t_1), ...) of a ZV, ZVD or EI shaper for the mode (omega [rad/s], zeta).

    With K = exp(-zeta pi / sqrt(1 - zeta^2)) and half the damped period
    T = pi / (omega sqrt(1 - zeta^2)) (Singer & Seering 1990; docs/controller.md):

    * ZV:  A = (1, K) / (1 + K), t = (0, T);
    * ZVD: A = (1, 2K, K^2) / (1 + K)^2, t = (0, T, 2T);
    * EI:  A = ((1 + V)/4, (1 - V)/2 K, (1 + V)/4 K^2) / sum, t = (0, T, 2T), V = ei_tolerance:
      Singhose's extra-insensitive shaper, exact for zeta = 0 (Singhose, Seering & Singer 1994),
      extended to damping by the same K weighting that turns ZVD's (1, 2, 1)/4 into its damped
      form; its residual vibration at the design mode is K^2 V / sum <= V.

    ``shaper = 0`` (none) gives the identity ((1.0, 0.0),).
    """
    if shaper == NO_SHAPER:
        return ((1.0, 0.0),)
    root = math.sqrt(1.0 - zeta * zeta)
    K = math.exp(-zeta * math.pi / root)
    half = math.pi / (omega * root)
    if shaper == ZV:
        total = 1.0 + K
        return ((1.0 / total, 0.0), (K / total, half))
    if shaper == ZVD:
        total = (1.0 + K) * (1.0 + K)
        return ((1.0 / total, 0.0), (2.0 * K / total, half), (K * K / total, 2.0 * half))
    if shaper == EI:
        first = 0.25 * (1.0 + ei_tolerance)
        second = 0.5 * (1.0 - ei_tolerance) * K
        third = first * (K * K)
        total = first + second + third
        return ((first / total, 0.0), (second / total, half), (third / total, 2.0 * half))
    raise ReferenceError(f"shaper = {shaper!r}: must be 0 (none), 1 (ZV), 2 (ZVD) or 3 (EI)")


def cascade(*shapers):
    """The convolution of impulse sequences: one shaper per mode applied in series.
    Amplitudes multiply and times add, in the order (first shaper's impulse, second's)."""
    out = ((1.0, 0.0),)
    for stage in shapers:
        out = tuple((a * b, s + u) for a, s in out for b, u in stage)
    return out


def residual_vibration(impulses, omega: float, zeta: float) -> float:
    """Residual vibration of a mode (omega, zeta) after the impulses (Singer & Seering 1990):

        V = exp(-zeta omega t_n) sqrt(C^2 + S^2),
        C = sum_k A_k exp(zeta omega t_k) cos(omega_d t_k),  S = the same with sin,

    omega_d = omega sqrt(1 - zeta^2), t_n the last impulse time: the amplitude left after t_n
    relative to that of a unit impulse applied at t_n (the normalisation of the EI tolerance).
    0 for a ZV or ZVD shaper designed for this mode. Against the unshaped command at the same
    time (which has decayed over t_n meanwhile) the shaped one leaves exp(zeta omega t_n) V;
    for any command, as the mode is linear."""
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    t_n = max(t for _, t in impulses)
    c = sum(a * math.exp(-zeta * omega * (t_n - t)) * math.cos(wd * t) for a, t in impulses)
    s = sum(a * math.exp(-zeta * omega * (t_n - t)) * math.sin(wd * t) for a, t in impulses)
    return math.hypot(c, s)


def _sixteen_digits(x: float) -> float:
    return float(f"{x:.16g}")


def shaper_parameters(modes, shapers=(ZVD, ZV), joints=(1, 2), ei_tolerance: float = DEFAULT_EI_TOLERANCE) -> dict:
    """Reference parameters shaping the given joints for the given modes.

    ``modes``: up to two (omega_n [rad/s], zeta) pairs, e.g. ``ftlm_plant.clamped_hub_modes(plant)``
    for a matching shaper; ``shapers``: the shaper type per mode (default ZVD on the first mode, ZV
    on the second); ``joints``: the joints to shape, with the same shaper (common) -- call once per
    joint for per-joint shapers. Frequencies and damping ratios are rounded to 16 significant
    digits, the precision of FMU parameter values in modelDescription and SSV files, so the
    package, the FMUs and an SSP get the same floats (for the default plant: DEFAULT_PLANT_MODES).
    """
    modes = list(modes)
    if not 1 <= len(modes) <= 2:
        raise ReferenceError(f"modes = {modes!r}: one or two (omega_n, zeta) pairs")
    if len(shapers) < len(modes):
        raise ReferenceError(f"shapers = {shapers!r}: one shaper type per mode ({len(modes)})")
    out = {}
    for j in joints:
        if j not in (1, 2):
            raise ReferenceError(f"joints = {joints!r}: joints are 1 and 2")
        for m, (omega, zeta) in enumerate(modes, start=1):
            out[f"mode{m}_shaper_{j}"] = int(shapers[m - 1])
            out[f"mode{m}_omega_{j}"] = _sixteen_digits(float(omega))
            out[f"mode{m}_zeta_{j}"] = _sixteen_digits(float(zeta))
        if len(modes) == 1:
            out[f"mode2_shaper_{j}"] = NO_SHAPER
        out[f"ei_tolerance_{j}"] = float(ei_tolerance)
    return out
