"""The fixed-time law as a sampled-data controller: implicit (consistent) discretisation of its
f2 terms and compensation of a one-sample computation delay (docs/controller.md, "Sampled data").

Why. The torque (eq. 22) feeds f2 back with the gain G = 1/(2 (k_b^2 - f1^2)) + 1 >= 1/(2 k_b^2) + 1
(4.125 N.m.s/rad on joint 2, k_b = 0.4 rad) into a hub of inertia J = 0.00302 kg.m^2: held over a
sample h, that is a discrete velocity loop with gain G h / J > 1 at h = 1 ms, and the law evaluated
as written (at the sample, zero-order hold) diverges at 2 ms, and at 1 ms once a one-step delay is
added. The paper's proof covers the continuous-time law only.

Implicit discretisation (per joint, ``discretisation_i = IMPLICIT``). The terms of eq. 22 that depend
on f2 (-G f2, -K21 sgn_s(f2)/sqrt(2), -(K22/4) f2^3) are evaluated at the f2 that the torque being
computed produces one sample later through a nominal hub model

    J_n theta'' = DZ_n(tau) - B_n theta'        (DZ_n: the deadzone of paper eq. 2, nominal data)

stepped with backward Euler on the damping, theta'+ = (theta' + b DZ_n(tau)) / (1 + b B_n), b = h/J_n,
and the outer loop linearised, lambda1+ = lambda1 + l (f1+ - f1) + h theta_d'', f1+ - f1 = h (theta'+ -
theta_d'), l = min(d lambda1/d f1, 0). That gives f2+ = alpha + gamma DZ_n(tau) with

    alpha = (1 - h l) theta' / (1 + b B_n) - lambda1 + h l theta_d' - h theta_d'',
    gamma = (1 - h l) b / (1 + b B_n) > 0,

and the torque is tau = T(x) at the root x of x = alpha + gamma DZ_n(T(x)), T the torque of eq. 22
as a function of f2 with the barrier gain G held at the sample and the two networks' outputs taken
at the end of the step: eqs. 32-33's backward-Euler update driven by f2 = x, with |psi| frozen at
its current value, gives psi+ = s (psi - c x Z), c = h Gamma, s = 1/(1 + c sigma + c |psi|^2), so
psi+.Z = s psi.Z - s c |Z|^2 x: a scaled output and one more gain on x (the network term is
sign-free but adapts fast, Gamma = 100; evaluated at the sample it made most of the torque's
chatter, docs/controller.md). T is strictly decreasing and DZ_n non-decreasing, so the root is
unique; :func:`solve_implicit_f2` finds it in closed form (deadzone band, then the branch of the
smooth sign, then a monotone cubic).
h -> 0: gamma, c -> 0, s -> 1, alpha -> f2 and x -> f2: the law as written, to first order in h.

Computation delay (``computation_delay = 1``, :class:`ComputationDelay`): the torque is computed at
t_k from the measurements at t_k and applied from t_k+1 on, so the output at t_k does not depend on
the inputs at t_k; then Gauss-Seidel and Jacobi masters give the same floats. The known delay is
compensated: the state at t_k+1 is predicted from the measurement at t_k and the torque already
applied over [t_k, t_k+1] (the nominal hub model; position by the trapezoid rule; reference by
Taylor from its velocity and acceleration), and the law (implicit or explicit) is evaluated there.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .gains import GainError
from .ieee_math import cbrt   # the same bits as the C law on every platform (math.cbrt is 3.11+)

__all__ = ["EXPLICIT", "IMPLICIT", "DISCRETISATIONS", "SampledData", "solve_implicit_f2", "implicit_f2_beyond_band",
           "cubic_root", "ComputationDelay"]

EXPLICIT = 0
"""The law evaluated as written at the sample (zero-order hold of its value)."""
IMPLICIT = 1
"""The f2 terms evaluated at the one-sample prediction of f2 the torque produces (module doc)."""
DISCRETISATIONS = {EXPLICIT: "explicit (the law as written at the sample)",
                   IMPLICIT: "implicit (f2 terms at the predicted f2 of the nominal hub model)"}


@dataclass(frozen=True)
class SampledData:
    """How the law is sampled: per-joint discretisation, computation delay, nominal hub model.

    Field names are FMU parameter names (fmu_src/controller_io.py). Defaults: implicit on both
    joints with the delay compensated (the controller FMUs' start values); the nominal model is
    the plant's Table 1 data (ftlm_plant.PlantParameters: J_hub = 0.06353616, 0.00301955 kg.m^2
    rounded to 4 digits, B = 4.0, 1.5 N.m.s/rad, deadzone +-1 N.m with slope 1).
    :meth:`as_written` is the paper's law evaluated at the sample with no delay.
    """

    discretisation_1: int = IMPLICIT
    discretisation_2: int = IMPLICIT
    computation_delay: int = 1
    nominal_inertia_1: float = 0.06354
    nominal_inertia_2: float = 0.003020
    nominal_damping_1: float = 4.0
    nominal_damping_2: float = 1.5
    nominal_deadzone_right_1: float = 1.0
    nominal_deadzone_right_2: float = 1.0
    nominal_deadzone_left_1: float = -1.0
    nominal_deadzone_left_2: float = -1.0
    nominal_deadzone_slope_1: float = 1.0
    nominal_deadzone_slope_2: float = 1.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.type in ("int", int):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or value not in (0, 1):
                    choice = ("0 (explicit) or 1 (implicit)" if f.name.startswith("discretisation")
                              else "0 (torque from the inputs of the same instant) or 1 (one-sample delay)")
                    raise GainError(f"{f.name} = {value!r}: must be {choice}")
                object.__setattr__(self, f.name, int(value))
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise GainError(f"{f.name} = {value!r}: must be a finite real number")
            value = float(value)
            base = f.name.rsplit("_", 1)[0]
            rule = {"nominal_inertia": (value > 0.0, "> 0"), "nominal_damping": (value >= 0.0, ">= 0"),
                    "nominal_deadzone_right": (value >= 0.0, ">= 0"),
                    "nominal_deadzone_left": (value <= 0.0, "<= 0"),
                    "nominal_deadzone_slope": (value > 0.0, "> 0")}[base]
            if not rule[0]:
                raise GainError(f"{f.name} = {value!r}: must be {rule[1]}")
            object.__setattr__(self, f.name, value)

    @classmethod
    def as_written(cls) -> "SampledData":
        """The paper's law at the sample, torque from the inputs of the same instant."""
        return cls(discretisation_1=EXPLICIT, discretisation_2=EXPLICIT, computation_delay=0)

    @classmethod
    def from_dict(cls, values, base: "SampledData | None" = None) -> "SampledData":
        """From a ``name -> value`` mapping; names not given keep ``base``'s values (default: the
        defaults). An unknown name raises GainError naming it."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = [k for k in values if k not in names]
        if unknown:
            raise GainError(f"unknown sampled-data parameter(s): {', '.join(map(str, unknown))}")
        return dataclasses.replace(base if base is not None else cls(), **dict(values))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def pair(self, base: str) -> tuple:
        return (getattr(self, base + "_1"), getattr(self, base + "_2"))

    @property
    def explicit_only(self) -> bool:
        return self.discretisation_1 == EXPLICIT and self.discretisation_2 == EXPLICIT


def cubic_root(c: float, a: float, q: float) -> float:
    """The root r >= 0 of c r^3 + a r = q (c >= 0, a > 0, q >= 0), r = 0 for q <= 0: a
    cancellation-free Cardano.

    The one place the implicit torque finds a root (the adaptation's backward Euler, fixed_time,
    uses the same function and writes it out in FixedTimeController.advance): swap it here, and in
    FixedTimeControllerNative.c's cubic_root, to change the method.
    """
    if q <= 0.0:
        return 0.0
    if c == 0.0:
        return q / a
    p = a / c
    qq = q / c
    if p > 1e100:                          # c negligible: r = q/a to machine precision
        return q / a
    s = math.sqrt(0.25 * qq * qq + p * p * p / 27.0)
    A = cbrt(0.5 * qq + s)
    B = p / (3.0 * A)
    return qq / (A * A + A * B + B * B)


def solve_implicit_f2(alpha: float, gamma: float, N: float, G: float, c21: float, band21: float,
                      sqrt_v2: float, c22: float, right: float, left: float, slope: float,
                      torque_at) -> float:
    """The root x of x = alpha + gamma DZ(T(x)), T(x) = N - G x - K21 sgn_s(x)/sqrt(2) - (K22/4) x^3.

    ``c21`` = K21/sqrt(2) (|x| >= sqrt(vartheta2)), ``band21`` = K21/(sqrt(vartheta2) sqrt(2)) (the
    slope of the smooth sign term inside its band), ``c22`` = K22/4; DZ(tau) = slope (tau - right)
    above ``right``, slope (tau - left) below ``left``, 0 between. ``torque_at(x)`` is T(x) as the
    law computes it (used for the deadzone band test only). gamma >= 0, G > 0.

    Cases: T(alpha) inside the deadzone band: x = alpha. Otherwise, with k = gamma slope and the
    break point b crossed, (1 + k G) x + k K21 sgn_s(x)/sqrt(2) + k (K22/4) x^3 = alpha + k (N - b),
    strictly increasing in x: the saturated branch of the smooth sign where the right-hand side is
    beyond the value at x = +-sqrt(vartheta2), else its linear band; then an odd monotone cubic.
    """
    tau = torque_at(alpha)
    if tau > right:
        brk = right
    elif tau < left:
        brk = left
    else:
        return alpha                               # the torque stays in the deadzone: f2+ = alpha
    return implicit_f2_beyond_band(alpha, gamma, N, G, c21, band21, sqrt_v2, c22, brk, slope)


def implicit_f2_beyond_band(alpha: float, gamma: float, N: float, G: float, c21: float, band21: float,
                            sqrt_v2: float, c22: float, brk: float, slope: float) -> float:
    """:func:`solve_implicit_f2` once T(alpha) is beyond the deadzone break point ``brk`` (its
    right or left end): the root of the strictly increasing equation of that function's doc."""
    k = gamma * slope
    q = alpha + k * (N - brk)
    lin = 1.0 + k * G
    cub = k * c22
    edge = lin * sqrt_v2 + k * c21 + cub * (sqrt_v2 * sqrt_v2 * sqrt_v2)   # left side at x = sqrt(vartheta2)
    if q >= edge:
        return cubic_root(cub, lin, q - k * c21)
    if q <= -edge:
        return -cubic_root(cub, lin, -q - k * c21)
    r = cubic_root(cub, lin + k * band21, abs(q))
    return r if q >= 0.0 else -r


class ComputationDelay:
    """A law (FixedTimeController, or the composite variant around it) with a one-sample
    computation delay, compensated by a one-step prediction (module doc).

    Same API as the law: ``compute(...)`` returns the torque applied from this communication
    point on, computed at the previous one (0 before the first ``advance``: parameters only),
    and records the inputs; it does not depend on them. ``advance(dt)`` predicts the state at
    t + dt from the recorded inputs and the applied torque, evaluates the law there (the torque
    for [t + dt, t + 2 dt]) and advances its adaptation over the step. Diagnostics (f1, f2, ...,
    barrier_status) are the law's, of that predicted state.
    """

    def __init__(self, law, sampling: SampledData) -> None:
        self.law = law
        self.sampling = sampling
        self.uses_deflection = bool(getattr(law, "uses_deflection", False))
        self._inner = law.law if self.uses_deflection else law
        J = sampling.pair("nominal_inertia")
        B = sampling.pair("nominal_damping")
        self._hub = tuple(zip(J, B, sampling.pair("nominal_deadzone_right"), sampling.pair("nominal_deadzone_left"),
                              sampling.pair("nominal_deadzone_slope")))
        self.reset_delay()

    def reset_delay(self) -> None:
        self._applied = (0.0, 0.0)
        self._inputs = None

    def reset(self) -> None:
        self.law.reset()
        self.reset_delay()

    @property
    def applied(self) -> tuple:
        """The torque applied over the current step (the output)."""
        return self._applied

    def compute(self, theta, dtheta, theta_d, dtheta_d, ddtheta_d, alpha=(0.0, 0.0), dalpha=(0.0, 0.0)):
        if self.uses_deflection:
            theta, dtheta = self.law.fed_output(theta, dtheta, alpha, dalpha)
        self._inputs = (float(theta[0]), float(theta[1]), float(dtheta[0]), float(dtheta[1]), float(theta_d[0]),
                        float(theta_d[1]), float(dtheta_d[0]), float(dtheta_d[1]), float(ddtheta_d[0]),
                        float(ddtheta_d[1]))
        return self._applied

    def predict(self, inputs, h: float) -> tuple:
        """The ten law inputs one step h ahead (joint 1, joint 2 per pair), under the applied torque."""
        th0, th1, dth0, dth1, thd0, thd1, dthd0, dthd1, ddthd0, ddthd1 = inputs
        out_th, out_dth = [0.0, 0.0], [0.0, 0.0]
        for i, (th, dth, tau) in enumerate(((th0, dth0, self._applied[0]), (th1, dth1, self._applied[1]))):
            J, B, right, left, slope = self._hub[i]
            if tau > right:
                u = slope * (tau - right)
            elif tau < left:
                u = slope * (tau - left)
            else:
                u = 0.0
            b = h / J
            dth_next = (dth + b * u) / (1.0 + b * B)     # backward Euler on the damping
            out_dth[i] = dth_next
            out_th[i] = th + 0.5 * h * (dth + dth_next)   # trapezoid rule
        half_h2 = 0.5 * h * h
        return (out_th[0], out_th[1], out_dth[0], out_dth[1],
                thd0 + h * dthd0 + half_h2 * ddthd0, thd1 + h * dthd1 + half_h2 * ddthd1,
                dthd0 + h * ddthd0, dthd1 + h * ddthd1, ddthd0, ddthd1)

    def advance(self, dt: float) -> None:
        if self._inputs is None:
            raise RuntimeError("advance() called before compute(): no measurement to predict from")
        dt = float(dt)
        if not (dt >= 0.0 and math.isfinite(dt)):
            raise ValueError(f"advance: dt = {dt!r} must be finite and >= 0")
        law = self._inner
        law.set_sample_period(dt)
        tau = law.compute_flat(*self.predict(self._inputs, dt))
        law.advance(dt)
        self._applied = tau

    def get_state(self) -> dict:
        return {"law": self.law.get_state(), "applied": tuple(self._applied), "inputs": self._inputs}

    def set_state(self, state: dict) -> None:
        self.law.set_state(state["law"])
        self._applied = tuple(float(x) for x in state["applied"])
        self._inputs = None if state["inputs"] is None else tuple(float(x) for x in state["inputs"])

    def diagnostics(self) -> dict:
        return self.law.diagnostics()

    def __getattr__(self, name):
        if name in ("law", "_inner"):
            raise AttributeError(name)
        return getattr(self._inner, name)
