"""The paper's neural-network fixed-time law (Section 3.1), per joint, in discrete time.

Reading of the equations (each stated in docs/controller.md as well):

* Per-joint form. The rig has two actuators, so Q -> theta (2 joint angles, the
  angles the adapter feeds, normally the hub angles) and every vector equation is
  applied per joint i with the per-joint gains of Section 4.1 (k_b = [0.6, 0.4]
  is per joint). f1_i^T f1_i -> f1_i^2, |f2| -> |f2_i|.
* eq. 12  f1_i = theta_i - theta_d_i
* eq. 15  L1_i = 1/2 ln(k_b_i^2 / (k_b_i^2 - f1_i^2))  (constant k_b: k_b' = 0, a = 0 in eq. 16)
* eq. 14  lambda1_i = -K11_i g_i L1_i^(1/2) - K12_i g_i L1_i^2 + theta_d_i' - (1/2 + mu_i) f1_i,
          g_i = f1_i (k_b_i^2 - f1_i^2) / D_i,  D_i = max(f1_i^2, vartheta1_i)  (Remark 2:
          f1^T f1 is replaced by vartheta1 where f1^T f1 < vartheta1).
          L1^(1/2) is computed as |f1| h(f1^2/k_b^2) with h a series-safe form of
          sqrt(-ln(1-u)/(2 k_b^2 u)), so there is no 0/0 anywhere and lambda1 -> theta_d'
          continuously as f1 -> 0 (including f1 = 0 exactly and f1^2 underflowing to 0).
* lambda1' (needed in S): the analytic derivative along the trajectory,
          lambda1_i' = (d lambda1_i / d f1_i) (theta_i' - theta_d_i') + theta_d_i'',
          with f1' = theta' - theta_d' measured (= f2 + lambda1 - theta_d', eq. 17).
          The K11 term's derivative contains g (L1^(1/2))' = |f1| / (2 h D), which is
          finite and -> 0 at f1 = 0 (the sign-like derivative of L1^(1/2) is multiplied by
          g -> 0 inside the smoothing band). d lambda1/d f1 jumps at f1^2 = vartheta1
          because the smoothing of Remark 2 has a kink there (D = max(.)): lambda1 is
          continuous, lambda1' is bounded with a finite jump.
* eq. 13  f2_i = theta_i' - lambda1_i
* S = [theta(2), theta'(2), lambda1(2), lambda1'(2)], S_tau = [tau_prev(2), theta(2),
  theta'(2), lambda1(2)] (eq. 20-21 with 8 inputs = the 2^8 = 256 cube-corner nodes).
  S_tau contains tau itself, which is what is being computed: the previous sample's
  torque tau_prev (the torque held over the last step) is used; 0 before the first step.
* eq. 22 with the leading sign corrected (the stability argument, eq. 26, needs
  -(1/2) f2^T f2 / (k_b^2 - f1^T f1) - f2^T f2):
          tau_i = -(1 / (2 (k_b_i^2 - f1_i^2)) + 1) f2_i + psi_i^T Z_i(S) + psi_tau_i^T Z_tau,i(S_tau)
                  - K21_i sgn_smooth(f2_i) / sqrt(2) - (K22_i / 4) f2_i |f2_i|^2
  since K21 f2/(f2^T f2) (1/2 f2^T f2)^(1/2) = K21 f2/(sqrt(2) |f2|) and
  K22 (1/2)^2 f2 f2^T f2 = (K22/4) f2 |f2|^2; then f2^T (.) gives exactly
  -K21 (1/2 f2^T f2)^(1/2) - K22 (1/2 f2^T f2)^2 of eq. 26.
  sgn_smooth(f2) = f2/|f2| if f2^2 >= vartheta2 else f2/sqrt(vartheta2)  (Remark 3).
* eqs. 32-33  psi_i' = -Gamma_i [Z_i(S) f2_i + psi_i |psi_i|^2 + sigma_i psi_i], same for
  psi_tau_i with Z_tau,i(S_tau), Gamma_tau_i, sigma_tau_i. One 256-weight vector per joint and
  network; Gamma = Gamma_i I_256 (Section 4.1).

Discrete time. ``compute`` evaluates the law at a communication point from the
measurements there (direct feedthrough) without touching the adaptive state;
the torque is held over [t, t + dt]. ``advance(dt)`` integrates eqs. 32-33 over
the step with Z(S), Z(S_tau), f2 of the last compute held (zero-order hold, as for
the torque) and stores the last torque as tau_prev.

Adaptation integrator: backward (implicit) Euler solved exactly. With b = Z f2
held and c = dt Gamma, psi_new = psi - c (b + psi_new (sigma + |psi_new|^2)), i.e.
psi_new = v / (1 + c (sigma + r^2)), v = psi - c b, where r = |psi_new| is the unique
positive root of c r^3 + (1 + c sigma) r = |v| (a monotone cubic, closed form).
It is unconditionally stable, monotone (no period-2 oscillation of the cubic
leakage for large c |psi|^2, which semi-implicit/exponential-Euler steps with the
norm frozen at the old value show), keeps the continuous law's equilibrium
exactly and is first-order accurate (local error O(dt^2)).
"""

from __future__ import annotations

import math
from operator import itemgetter

import numpy as np

from .gains import BARRIER_SATURATE, FixedTimeGains
from .rbf import N_NODES, GaussianRBFBank
from .sampled import EXPLICIT, SampledData, implicit_f2_beyond_band
from .sampled import cubic_root as _cubic_root   # positive root of c r^3 + a r = q (Cardano)
from .ieee_math import cbrt as _cbrt, log1p as _log1p   # the same bits as the C law on every platform (math.cbrt is 3.11+)

__all__ = [
    "BarrierViolation",
    "BARRIER_SATURATION_FRACTION",
    "barrier",
    "barrier_terms",
    "virtual_control",
    "smooth_sign",
    "implicit_leakage_step",
    "FixedTimeController",
]

BARRIER_SATURATION_FRACTION = 1.0 - 1e-3
"""barrier_guard = 1: inside the barrier terms f1 is clipped to +-(1 - 1e-3) k_b.

This bounds the barrier gain 1/(2 (k_b^2 - f1^2)) + 1 by about 250/k_b^2 + 1
(about 700 for k_b = 0.6 rad, 1560 for 0.4 rad) and L1 by about 3.1, large enough
to act as a strong barrier, small enough to keep the torque finite and the
discrete loop from being dominated by a 1e6-scale gain. The clip is applied
whenever |f1| > 0.999 k_b (not only beyond k_b), so the saturated law is
continuous in f1; status 1 is reported only for |f1| >= k_b."""

_SQRT2 = math.sqrt(2.0)
_SERIES_U = 1e-4   # below this u = f1^2/k_b^2, -ln(1-u)/u is evaluated by its series


class BarrierViolation(ValueError):
    """|f1_i| >= k_b_i: the barrier Lyapunov function (eq. 15) is undefined."""


def _log_ratio(u: float) -> float:
    """-ln(1 - u)/u for 0 <= u < 1, series near 0 (error < u^4/5 relative)."""
    if u < _SERIES_U:
        return 1.0 + u * (0.5 + u * (1.0 / 3.0 + u * 0.25))
    return -_log1p(-u) / u


def barrier(f1: float, k_b: float) -> float:
    """Eq. 15, per joint: L1 = 1/2 ln(k_b^2 / (k_b^2 - f1^2)), for |f1| < k_b."""
    u = (f1 * f1) / (k_b * k_b)
    return 0.5 * u * _log_ratio(u)


def barrier_terms(f1, k_b, K11, K12, vartheta1):
    """The barrier part of eq. 14, -K11 g L1^(1/2) - K12 g L1^2 (Remark 2 smoothing),
    with its derivative with respect to f1 and L1 (eq. 15). Requires |f1| < k_b.

    Returns ``(terms, dterms_df1, L1)``; finite and continuous through f1 = 0 with no
    division by f1 (L1^(1/2) = |f1| h, g (L1^(1/2))' = |f1| / (2 h D), g (L1^2)' = 2 L1 f1^2 / D).
    """
    kb2 = k_b * k_b
    e2 = f1 * f1
    u = e2 / kb2
    ratio = _log_ratio(u)
    L1 = 0.5 * u * ratio                   # eq. 15
    h = math.sqrt(ratio / (2.0 * kb2))     # L1^(1/2) = |f1| h
    sqrt_L1 = abs(f1) * h
    if e2 >= vartheta1:
        D = e2
        dg = -kb2 / e2 - 1.0               # d/df1 of (kb2 - f1^2)/f1
    else:
        D = vartheta1
        dg = (kb2 - 3.0 * e2) / vartheta1  # d/df1 of f1 (kb2 - f1^2)/vartheta1
    g = f1 * (kb2 - e2) / D
    L1sq = L1 * L1
    terms = -K11 * g * sqrt_L1 - K12 * g * L1sq
    dterms = (-K11 * (dg * sqrt_L1 + abs(f1) / (2.0 * h * D))
              - K12 * (dg * L1sq + 2.0 * L1 * e2 / D))
    return terms, dterms, L1


def virtual_control(f1, k_b, K11, K12, mu, vartheta1, dtheta_d):
    """Eq. 14 per joint with the Remark 2 smoothing, and its derivative with respect to f1.

    lambda1 = -K11 g L1^(1/2) - K12 g L1^2 + theta_d' - (1/2 + mu) f1,
    g = f1 (k_b^2 - f1^2) / max(f1^2, vartheta1).
    Returns ``(lambda1, dlambda1_df1, L1)``. Requires |f1| < k_b. Finite and
    continuous through f1 = 0 (lambda1 -> theta_d'); no division by f1 anywhere.
    lambda1' along the trajectory is dlambda1_df1 * (theta' - theta_d') + theta_d''.
    """
    terms, dterms, L1 = barrier_terms(f1, k_b, K11, K12, vartheta1)
    return terms + dtheta_d - (0.5 + mu) * f1, dterms - (0.5 + mu), L1


def smooth_sign(f2: float, vartheta2: float) -> float:
    """Remark 3: f2/|f2| where f2^2 >= vartheta2, else f2/sqrt(vartheta2)."""
    if f2 * f2 >= vartheta2:
        return 1.0 if f2 > 0 else -1.0
    return f2 / math.sqrt(vartheta2)


def _torque(x, G, n_dyn, n_dz, v2, sv2, K21, c21, c22):
    """Eq. 22 (sign corrected) at f2 = x with the barrier gain G and the network outputs n_dyn,
    n_dz: the operations of FixedTimeController.compute_flat's torque, in its order."""
    if x * x >= v2:
        s21 = c21 if x > 0 else -c21                     # K21 sgn / sqrt(2), sgn = +-1
    else:
        s21 = K21 * (x / sv2) / _SQRT2
    return -G * x + n_dyn + n_dz - s21 - c22 * x * x * x


def implicit_leakage_step(psi: np.ndarray, forcing: np.ndarray, gamma: float, sigma: float, dt: float) -> np.ndarray:
    """One backward-Euler step of psi' = -gamma (forcing + psi |psi|^2 + sigma psi), forcing held.

    Reference (allocating) form of the integrator used by FixedTimeController.advance.
    """
    c = dt * gamma
    v = np.asarray(psi, dtype=float) - c * np.asarray(forcing, dtype=float)
    r = _cubic_root(c, 1.0 + c * sigma, float(np.sqrt(np.dot(v, v))))
    return v / (1.0 + c * (sigma + r * r))


class FixedTimeController:
    """Two-joint fixed-time controller (eqs. 12-15, 22, 32-33) for a co-simulation adapter.

    Usage per communication point t::

        tau = ctrl.compute(theta, dtheta, theta_d, dtheta_d, ddtheta_d)  # any number of times
        ctrl.advance(dt)                                                  # once, when [t, t+dt] is taken

    ``compute`` does not change the adaptive state (weights, tau_prev); it only
    overwrites the held quantities and diagnostics of the last call.
    All vector arguments are length-2 sequences [joint 1, joint 2] in rad, rad/s, rad/s^2.

    ``compute_flat(th1, th2, dth1, dth2, thd1, thd2, dthd1, dthd2, ddthd1, ddthd2)`` is the same
    law with scalar arguments returning a tuple (the FMU's hot path); ``diagnostic_values()``
    gives the diagnostics below as 18 plain floats (order ``DIAGNOSTIC_FIELDS``).

    Diagnostics after compute (tuples (joint 1, joint 2) of floats, of the last compute):
    ``f1, f2, lambda1, dlambda1, barrier_L1, nn_dynamics (psi_i^T Z_i(S)),
    nn_deadzone (psi_tau_i^T Z_tau,i(S_tau)), tau``; ``weight_norm, weight_tau_norm``
    (current weights); ``barrier_status`` (0 ok, 1 = some |f1_i| >= k_b_i at the last
    compute) and ``barrier_message`` ('' when ok).
    """

    def __init__(self, gains: FixedTimeGains | None = None, sampling: SampledData | None = None) -> None:
        self.gains = gains if gains is not None else FixedTimeGains()
        # None: the law as written at the sample (explicit); the computation delay of
        # ``sampling`` is ComputationDelay's (ftlm_controller.sampled), not this class's
        self.sampling = sampling if sampling is not None else SampledData.as_written()
        g = self.gains
        self._k_b = g.pair("k_b")
        self._K11 = g.pair("K11")
        self._K12 = g.pair("K12")
        self._K21 = g.pair("K21")
        self._K22 = g.pair("K22")
        self._mu = g.pair("mu")
        self._v1 = g.pair("vartheta1")
        self._v2 = g.pair("vartheta2")
        self._sqrt_v2 = tuple(math.sqrt(v) for v in self._v2)
        # per-joint constants of the scalar part, in the form the hot path uses them; each is
        # the same float the written-out expression produces (kb*kb, 2.0*kb2, -K11, 0.5 + mu, ...)
        self._joint = tuple(
            (kb, kb * kb, 2.0 * (kb * kb), -K11, K12, v1, 0.5 + mu, BARRIER_SATURATION_FRACTION * kb)
            for kb, K11, K12, v1, mu in zip(self._k_b, self._K11, self._K12, self._v1, self._mu))
        self._torque = tuple(
            (v2, sv2, K21, K21 / _SQRT2, 0.25 * K22)
            for v2, sv2, K21, K22 in zip(self._v2, self._sqrt_v2, self._K21, self._K22))
        # rows: [psi_1, psi_2, psi_tau_1, psi_tau_2]
        self._gamma = g.pair("Gamma") + g.pair("Gamma_tau")
        self._sigma = g.pair("sigma") + g.pair("sigma_tau")
        self._saturate = g.barrier_guard == BARRIER_SATURATE
        sd = self.sampling
        self._implicit = tuple(d != EXPLICIT for d in sd.pair("discretisation"))
        # per joint: nominal J, B, deadzone right, left, slope; K21/(sqrt(vartheta2) sqrt(2))
        self._nominal = tuple(zip(sd.pair("nominal_inertia"), sd.pair("nominal_damping"),
                                  sd.pair("nominal_deadzone_right"), sd.pair("nominal_deadzone_left"),
                                  sd.pair("nominal_deadzone_slope")))
        self._band21 = tuple(K21 / sv2 / _SQRT2 for K21, sv2 in zip(self._K21, self._sqrt_v2))
        self._h = 0.0                               # sample period of the implicit solve
        # per joint (b/(1 + b B), 1/(1 + b B), c, 1 + c sigma of its two weight rows), b = h/J, c = h Gamma
        self._hub_step = ((0.0, 1.0, 0.0, 1.0, 0.0, 1.0),) * 2
        # Basis layers. Z_i(S) depends on joint i only through xi_i; when xi_1 = xi_2 and
        # xi_tau_1 = xi_tau_2 (both paper sets) only 2 distinct layers are evaluated.
        self._shared = g.xi_1 == g.xi_2 and g.xi_tau_1 == g.xi_tau_2
        m = 2 if self._shared else 4
        R = 4 // m                                  # weight rows per layer
        self._m = m
        self._R = R
        self._zrow = tuple(k // R for k in range(4))   # layer of weight row k: (0, 0, 1, 1) or (0, 1, 2, 3)
        self._bank = GaussianRBFBank((g.xi_1, g.xi_tau_1) if self._shared
                                     else (g.xi_1, g.xi_2, g.xi_tau_1, g.xi_tau_2))
        # One buffer per step, shape (m, R + 1, 256): block j holds the R weight rows that use
        # layer j (row k = j R + r of [psi_1, psi_2, psi_tau_1, psi_tau_2] at [j, r]) and, last,
        # that layer Z_j of the last compute, so that the weight update and the products psi.Z,
        # |Z|^2 are broadcast operations. Double-buffered: the weight update of advance writes
        # the other buffer (applied by the next compute, see below), whose compute writes Z there.
        self._bufs = (np.zeros((m, R + 1, N_NODES)), np.zeros((m, R + 1, N_NODES)))
        # raw inputs v = [theta(2), theta'(2), lambda1(2), lambda1'(2), tau_prev(2)]; S and S_tau
        # pick from v, so the terms of all half exponents pick from x = [v, v*v, 1]
        # (GaussianRBFBank.term_index)
        s_idx, st_idx = (0, 1, 2, 3, 4, 5, 6, 7), (8, 9, 0, 1, 2, 3, 4, 5)
        rows_inputs = (s_idx, st_idx) if self._shared else (s_idx, s_idx, st_idx, st_idx)
        term_index = self._bank.term_index(rows_inputs, 10)
        n_terms = len(term_index)
        # One input buffer per compute: [terms | s_0..s_3 | f_0..f_3], filled with one
        # assignment from x + _Mv; advance only computes s_k, f_k (Python floats, _Mv) and marks
        # the update psi_k <- s_k psi_k + f_k Z_j pending; the next compute applies it before
        # evaluating the new Z (_flush does the same for readers of the weights).
        self._inbuf = np.zeros(n_terms + 8)
        self._fill = itemgetter(*term_index, *range(21, 29))
        terms = self._inbuf[:n_terms]
        self._scale = self._inbuf[n_terms:n_terms + 4].reshape(m, R, 1)
        self._forcing = self._inbuf[n_terms + 4:].reshape(m, R, 1)
        # per buffer: (buffer, weights (m, R, 256), Z as (m, 1, 256), evaluate)
        self._views = tuple((b, b[:, :R], b[:, R:], self._bank.bind(b[:, R:], terms)) for b in self._bufs)
        self._update_tmp = np.empty((m, R, N_NODES))   # f Z of the weight update
        # [psi_k Z_j, |Z_j|^2] per node, then their pairwise sums over the 256 nodes (np.add.reduce)
        self._gram_products = np.empty((m, R + 1, N_NODES))
        self._gram = np.empty((m, R + 1))
        self._gram_flat = self._gram.reshape(-1)      # a view: read with one tolist()
        if self._shared:
            self._pick = itemgetter(0, 1, 3, 4, 2, 2, 5, 5)      # flat gram -> nn_0..3, zz_0..3
        else:
            self._pick = itemgetter(0, 2, 4, 6, 1, 3, 5, 7)
        self._dt = None                             # dt of the cached per-row constants
        self._rows = ()
        self._cur = 0
        self._zbuf = 0                              # buffer holding the held Z
        self._Mv = [0.0] * 8                        # [s_0..s_3, f_0..f_3] of the pending update
        self._pending = False
        self._tau_prev = [0.0, 0.0]                 # torque held over the last step (S_tau)
        self._wnorm = [0.0, 0.0, 0.0, 0.0]          # |rows of W| after the last advance
        # held quantities of the last compute
        self._held_f2 = [0.0, 0.0]
        self._held_tau = [0.0, 0.0]
        self._held_nn = [0.0, 0.0, 0.0, 0.0]        # psi_k . Z_k
        self._held_zz = [0.0, 0.0, 0.0, 0.0]        # |Z_k|^2
        self._held_ww = [0.0, 0.0, 0.0, 0.0]        # |psi_k|^2 of the current weights
        self._held_valid = False
        self._fresh = False                         # a compute since the last advance
        # diagnostics of the last compute: tuples (joint 1, joint 2)
        self.tau = (0.0, 0.0)
        self._diag_row = [0.0] * 14
        self.barrier_status = 0
        self.barrier_message = ""

    # diagnostics of the last compute, (joint 1, joint 2), read from the row compute stores
    f1 = property(lambda self: tuple(self._diag_row[0:2]), doc="f1 = theta - theta_d (eq. 12)")
    f2 = property(lambda self: tuple(self._diag_row[2:4]), doc="f2 = theta' - lambda1 (eq. 13)")
    lambda1 = property(lambda self: tuple(self._diag_row[4:6]), doc="virtual control (eq. 14)")
    dlambda1 = property(lambda self: tuple(self._diag_row[6:8]), doc="lambda1' along the trajectory")
    barrier_L1 = property(lambda self: tuple(self._diag_row[8:10]), doc="L1 (eq. 15)")
    nn_dynamics = property(lambda self: tuple(self._diag_row[10:12]), doc="psi_i^T Z_i(S)")
    nn_deadzone = property(lambda self: tuple(self._diag_row[12:14]), doc="psi_tau_i^T Z_tau,i(S_tau)")

    # ------------------------------------------------------------------ law
    def compute(self, theta, dtheta, theta_d, dtheta_d, ddtheta_d) -> np.ndarray:
        """Torque [N.m] (new array, shape (2,)) at this communication point. Does not
        change weights or tau_prev. Raises BarrierViolation (barrier_guard 0) when some
        |f1_i| >= k_b_i, ValueError on non-finite torque (e.g. NaN inputs)."""
        return np.array(self.compute_flat(theta[0], theta[1], dtheta[0], dtheta[1], theta_d[0], theta_d[1],
                                          dtheta_d[0], dtheta_d[1], ddtheta_d[0], ddtheta_d[1]))

    def compute_flat(self, th0, th1, dth0, dth1, thd0, thd1, dthd0, dthd1, ddthd0, ddthd1) -> tuple:
        """``compute`` with the ten inputs as scalars; returns the torque as a tuple of floats."""
        th = (float(th0), float(th1))
        dth = (float(dth0), float(dth1))
        thd = (float(thd0), float(thd1))
        dthd = (float(dthd0), float(dthd1))
        ddthd = (float(ddthd0), float(ddthd1))

        if not math.isfinite(th[0] + th[1] + dth[0] + dth[1] + thd[0] + thd[1]
                             + dthd[0] + dthd[1] + ddthd[0] + ddthd[1]):
            raise ValueError(f"fixed-time controller: non-finite input (theta={th}, dtheta={dth}, "
                                 f"theta_d={thd}, dtheta_d={dthd}, ddtheta_d={ddthd})")
        f1 = (th[0] - thd[0], th[1] - thd[1])                # eq. 12
        status = 0
        message = ""
        lam = [0.0, 0.0]
        dlam = [0.0, 0.0]
        slope = [0.0, 0.0]
        L1 = [0.0, 0.0]
        gain = [0.0, 0.0]
        saturate = self._saturate
        joint = self._joint
        for i in (0, 1):
            e = f1[i]
            kb, kb2, two_kb2, nK11, K12, v1, mu_h, lim = joint[i]
            ae = abs(e)
            if not ae < kb:
                status = 1
                message += (f"{'; ' if message else ''}barrier violated on joint {i + 1}: "
                            f"|f1_{i + 1}| = |{th[i]!r} - {thd[i]!r}| = {ae!r} rad >= k_b_{i + 1} = {kb!r} rad")
                if not saturate:
                    continue                                 # raises below
            ec = e
            if saturate and ae > lim:
                ec = math.copysign(lim, e)
            # barrier_terms(ec, kb, K11, K12, v1) written out (same operations, same floats)
            e2 = ec * ec
            u = e2 / kb2
            if u < _SERIES_U:
                ratio = 1.0 + u * (0.5 + u * (1.0 / 3.0 + u * 0.25))
            else:
                ratio = -_log1p(-u) / u
            L = 0.5 * u * ratio                              # eq. 15
            h = math.sqrt(ratio / two_kb2)                   # L1^(1/2) = |f1| h
            aec = abs(ec)
            sqrt_L1 = aec * h
            if e2 >= v1:
                D = e2
                dg = -kb2 / e2 - 1.0
            else:
                D = v1
                dg = (kb2 - 3.0 * e2) / v1
            g = ec * (kb2 - e2) / D
            Lsq = L * L
            bt = nK11 * g * sqrt_L1 - K12 * g * Lsq
            if ec != e:
                dbt = 0.0                                    # saturated barrier terms are flat in f1
            else:
                dbt = (nK11 * (dg * sqrt_L1 + aec / (2.0 * h * D))
                       - K12 * (dg * Lsq + 2.0 * L * e2 / D))
            L1[i] = L
            lam[i] = bt + dthd[i] - mu_h * e                 # eq. 14
            slope[i] = dbt - mu_h                            # d lambda1 / d f1
            dlam[i] = slope[i] * (dth[i] - dthd[i]) + ddthd[i]  # lambda1'
            gain[i] = 0.5 / (kb2 - e2) + 1.0
        self.barrier_status = status
        self.barrier_message = message
        if status and not saturate:
            self._diag_row[0:2] = f1
            self._held_valid = False
            raise BarrierViolation(message)

        f2 = [dth[0] - lam[0], dth[1] - lam[1]]             # eq. 13
        self._held_valid = False                             # until this compute completes
        tp0, tp1 = self._tau_prev
        a0, a1 = th
        b0, b1 = dth
        c0, c1 = lam
        d0, d1 = dlam
        x = [a0, a1, b0, b1, c0, c1, d0, d1, tp0, tp1,
             a0 * a0, a1 * a1, b0 * b0, b1 * b1, c0 * c0, c1 * c1, d0 * d0, d1 * d1, tp0 * tp0, tp1 * tp1,
             1.0]
        cur = self._cur
        self._inbuf[:] = self._fill(x + self._Mv)
        if self._pending:
            # the last advance's weight update into the other buffer, then the new Z there
            nxt = 1 - cur
            _, W, Zb, _ = self._views[cur]
            W_new = self._views[nxt][1]
            tmp = self._update_tmp
            np.multiply(Zb, self._forcing, out=tmp)          # f Z
            np.multiply(W, self._scale, out=W_new)           # s psi
            np.add(W_new, tmp, out=W_new)
            self._cur = cur = nxt
            self._pending = False
        buf, _, Zb, evaluate = self._views[cur]
        evaluate()                                           # Z, Z_tau (eq. 10) into this buffer
        self._zbuf = cur
        products = self._gram_products
        np.multiply(buf, Zb, out=products)                   # psi_k Z_j and Z_j Z_j, per node
        np.add.reduce(products, axis=2, out=self._gram)      # pairwise sums over the nodes
        n0, n1, n2, n3, z0, z1, z2, z3 = self._pick(self._gram_flat.tolist())
        nn = [n0, n1, n2, n3]
        self._held_zz = zz = [z0, z1, z2, z3]
        self._held_nn = nn
        ww = self._held_ww

        tau = [0.0, 0.0]
        torque = self._torque
        h = self._h
        for i in (0, 1):
            x = f2[i]
            v2, sv2, K21, c21, c22 = torque[i]
            if self._implicit[i] and h > 0.0:
                # the f2 terms at the f2 this torque produces one sample later (ftlm_controller.sampled)
                beta, keep, c_dyn, a_dyn, c_dz, a_dz = self._hub_step[i]
                l = slope[i] if slope[i] < 0.0 else 0.0
                outer = 1.0 - h * l
                alpha = outer * (dth[i] * keep) - lam[i] + h * l * dthd[i] - h * ddthd[i]
                # the networks' outputs at the end of the step: eqs. 32-33's backward-Euler update
                # driven by the predicted f2 = x, with |psi| frozen at its current value, is
                # s (psi - c x Z), so psi.Z becomes s psi.Z - s c |Z|^2 x (a gain on x);
                # c = h Gamma, a = 1 + c sigma per row (set_sample_period)
                k = 2 + i
                s = 1.0 / (a_dyn + c_dyn * ww[i])
                n_dyn = s * nn[i]
                G = gain[i] + s * c_dyn * zz[i]
                s = 1.0 / (a_dz + c_dz * ww[k])
                n_dz = s * nn[k]
                G = G + s * c_dz * zz[k]
                # solve_implicit_f2 written out: T(alpha) in the deadzone band gives x = alpha
                t = _torque(alpha, G, n_dyn, n_dz, v2, sv2, K21, c21, c22)
                _, _, right, left, dz_slope = self._nominal[i]
                if t > right:
                    x = implicit_f2_beyond_band(alpha, outer * beta, n_dyn + n_dz, G, c21, self._band21[i], sv2,
                                                c22, right, dz_slope)
                    t = _torque(x, G, n_dyn, n_dz, v2, sv2, K21, c21, c22)
                elif t < left:
                    x = implicit_f2_beyond_band(alpha, outer * beta, n_dyn + n_dz, G, c21, self._band21[i], sv2,
                                                c22, left, dz_slope)
                    t = _torque(x, G, n_dyn, n_dz, v2, sv2, K21, c21, c22)
                tau[i] = t
                continue
            if x * x >= v2:
                s21 = c21 if x > 0 else -c21                 # K21 sgn / sqrt(2), sgn = +-1
            else:
                s21 = K21 * (x / sv2) / _SQRT2
            tau[i] = (-gain[i] * x + nn[i] + nn[2 + i]
                      - s21
                      - c22 * x * x * x)                     # eq. 22, sign corrected
        t0, t1 = tau
        if not (math.isfinite(t0) and math.isfinite(t1)):
            raise ValueError(f"fixed-time controller: non-finite torque {tau} "
                             f"(theta={th}, dtheta={dth}, theta_d={thd}, dtheta_d={dthd}, ddtheta_d={ddthd})")

        self._held_f2 = f2
        self._held_tau = tau
        self._held_valid = True
        self._fresh = True
        self.tau = out = (t0, t1)
        self._diag_row = [f1[0], f1[1], f2[0], f2[1], lam[0], lam[1], dlam[0], dlam[1],
                          L1[0], L1[1], nn[0], nn[1], nn[2], nn[3]]
        return out

    def set_sample_period(self, h: float) -> None:
        """The sample period h of the implicit solve (the step the torque is held over). advance(dt)
        sets it to dt; before the first step it is 0, where the implicit law is the explicit one."""
        h = float(h)
        if not (h >= 0.0 and math.isfinite(h)):
            raise ValueError(f"sample period h = {h!r} must be finite and >= 0")
        if h == self._h:
            return
        steps = []
        for i, (J, B, _, _, _) in enumerate(self._nominal):
            b = h / J
            keep = 1.0 / (1.0 + b * B)                        # backward Euler on the damping
            c_dyn, c_dz = h * self._gamma[i], h * self._gamma[2 + i]
            steps.append((b * keep, keep, c_dyn, 1.0 + c_dyn * self._sigma[i], c_dz, 1.0 + c_dz * self._sigma[2 + i]))
        self._hub_step = tuple(steps)
        self._h = h

    DIAGNOSTIC_FIELDS = ("f1", "f2", "lambda1", "dlambda1", "barrier_L1", "nn_dynamics", "nn_deadzone",
                         "weight_norm", "weight_tau_norm")
    """Order of ``diagnostic_values()``: each field for joint 1, then joint 2."""

    def diagnostic_values(self) -> list:
        """The diagnostics of the last compute and the current weight norms as 18 plain floats
        (new list), in the order of ``DIAGNOSTIC_FIELDS`` (joint 1, joint 2 each)."""
        return self._diag_row + self._wnorm

    # ----------------------------------------------------------- adaptation
    def advance(self, dt: float) -> None:
        """Take the step [t, t + dt]: integrate eqs. 32-33 with the last compute's Z, Z_tau
        and f2 held (backward Euler, exact cubic solve), then tau_prev <- last torque."""
        if not self._held_valid:
            raise RuntimeError("advance() called before compute(): nothing to hold over the step")
        dt = float(dt)
        if not (dt >= 0.0 and math.isfinite(dt)):
            raise ValueError(f"advance: dt = {dt!r} must be finite and >= 0")
        if self._pending:
            self._flush()                    # a second advance without compute in between
        if dt != self._h:
            self.set_sample_period(dt)       # the next compute's implicit solve holds over dt
        cur = self._cur
        view = self._views[cur]
        if not self._fresh:
            # a second advance over the same held inputs: the held Z into this buffer and
            # psi.Z of the current weights (rare path)
            if self._zbuf != cur:
                view[2][...] = self._views[self._zbuf][2]
                self._zbuf = cur
            self._held_nn = self._gram_of(view)[:4]
        if dt != self._dt:
            self._set_step(dt)
        f0, f1 = self._held_f2
        nn = self._held_nn
        zz = self._held_zz
        ww = self._held_ww
        wnorm = self._wnorm
        Mv = [0.0] * 8
        sqrt = math.sqrt
        cbrt = _cbrt
        for k, ck, a, p, p3, linear in self._rows:
            cf = ck * (f1 if k & 1 else f0)
            # |v|^2 = |psi - c f2 Z|^2 from |psi|^2, psi.Z and |Z|^2
            vsq = ww[k] - 2.0 * cf * nn[k] + cf * cf * zz[k]
            # r = _cubic_root(ck, a, |v|) written out, with the dt-only terms cached
            if not vsq > 0.0:
                r = 0.0
            elif linear:
                r = sqrt(vsq) / a
            else:
                qq = sqrt(vsq) / ck
                A = cbrt(0.5 * qq + sqrt(0.25 * qq * qq + p3))
                B = p / (3.0 * A)
                r = qq / (A * A + A * B + B * B)
            wnorm[k] = r
            ww[k] = r * r                    # |psi_new| = |v| / (a + c r^2) = r exactly
            sk = 1.0 / (a + ck * r * r)
            Mv[k] = sk
            Mv[4 + k] = -sk * cf
        # psi_new = (psi - c f2 Z) / (1 + c (sigma + r^2)) = s psi + f Z for the 4 rows, applied
        # by the next compute (or _flush) into the other buffer
        self._Mv = Mv
        self._pending = True
        self._fresh = False
        self._tau_prev = list(self._held_tau)

    def _flush(self) -> None:
        """Apply a pending weight update (see __init__) now: the same operations as compute."""
        if self._pending:
            cur = self._cur
            self._inbuf[self._inbuf.size - 8:] = self._Mv
            nxt = 1 - cur
            _, W, Zb, _ = self._views[cur]
            W_new = self._views[nxt][1]
            np.multiply(Zb, self._forcing, out=self._update_tmp)
            np.multiply(W, self._scale, out=W_new)
            np.add(W_new, self._update_tmp, out=W_new)
            self._cur = nxt
            self._pending = False

    def _gram_of(self, view) -> list:
        """[psi_0 . Z, .., psi_3 . Z, |Z_j(0)|^2, .., |Z_j(3)|^2] of a buffer, summed as compute sums."""
        np.multiply(view[0], view[2], out=self._gram_products)
        np.add.reduce(self._gram_products, axis=2, out=self._gram)
        return list(self._pick(self._gram_flat.tolist()))

    def _set_step(self, dt: float) -> None:
        """Per-row constants of advance that depend on dt only (those of _cubic_root)."""
        rows = []
        for k in range(4):
            ck = dt * self._gamma[k]
            a = 1.0 + ck * self._sigma[k]
            linear = ck == 0.0
            p = p3 = 0.0
            if not linear:
                p = a / ck
                linear = p > 1e100              # c negligible: r = q/a to machine precision
                p3 = p * p * p / 27.0
            rows.append((k, ck, a, p, p3, linear))
        self._rows = tuple(rows)
        self._dt = dt

    # ------------------------------------------------------------ state
    @property
    def _W(self) -> np.ndarray:
        """The current weights (4, 256), rows [psi_1, psi_2, psi_tau_1, psi_tau_2] (a view or a
        copy, depending on the layout: read only)."""
        self._flush()
        return self._views[self._cur][1].reshape(4, N_NODES)

    @property
    def _Z(self) -> np.ndarray:
        """The held layers Z of the last compute, (m, 256) view."""
        return self._views[self._zbuf][2][:, 0]

    @property
    def weights(self) -> np.ndarray:
        """Copy of psi, shape (2, 256): row i = joint i+1."""
        return self._W[:2].copy()

    @property
    def weights_tau(self) -> np.ndarray:
        """Copy of psi_tau, shape (2, 256)."""
        return self._W[2:].copy()

    @property
    def weight_norm(self) -> np.ndarray:
        """|psi_i| per joint."""
        return np.array(self._wnorm[:2])

    @property
    def weight_tau_norm(self) -> np.ndarray:
        """|psi_tau_i| per joint."""
        return np.array(self._wnorm[2:])

    @property
    def tau_prev(self) -> np.ndarray:
        """Torque held over the last step (the tau entry of S_tau)."""
        return np.array(self._tau_prev)

    def get_state(self) -> dict:
        """Copies of everything later outputs depend on (restore with set_state: bit-exact)."""
        return {
            "psi": self._W[:2].copy(),
            "psi_tau": self._W[2:].copy(),
            "weight_norms": np.array(self._wnorm),
            "tau_prev": np.array(self._tau_prev),
            "held_Z": self._Z.copy(),
            "held_f2": np.array(self._held_f2),
            "held_tau": np.array(self._held_tau),
            "held_nn": np.array(self._held_nn),
            "held_zz": np.array(self._held_zz),
            "held_ww": np.array(self._held_ww),
            "held_valid": bool(self._held_valid),
            "fresh": bool(self._fresh),
            "sample_period": self._h,
            # the diagnostics of the last compute: with a computation delay they are outputs
            "diagnostics": list(self._diag_row),
            "tau": tuple(self.tau),
            "barrier_status": self.barrier_status,
            "barrier_message": self.barrier_message,
        }

    def set_state(self, state: dict) -> None:
        """Restore a ``get_state()`` snapshot (values are copied).

        ``held_ww`` is |psi_k|^2 as carried by advance (r_k^2); if the snapshot's psi was
        edited so that it no longer matches (relative 1e-9), the exact norms are used."""
        psi = np.asarray(state["psi"], dtype=float)
        psi_tau = np.asarray(state["psi_tau"], dtype=float)
        Z = np.asarray(state["held_Z"], dtype=float)
        self._pending = False                       # the restored weights replace any pending update
        cur = self._views[self._cur]
        if psi.shape != (2, N_NODES) or psi_tau.shape != (2, N_NODES) or Z.shape != (self._m, N_NODES):
            raise ValueError(f"set_state: psi/psi_tau must be (2, 256) and held_Z {(self._m, N_NODES)}")
        W = np.concatenate([psi, psi_tau])
        cur[1][...] = W.reshape(cur[1].shape)
        cur[2][...] = Z[:, None, :]
        self._zbuf = self._cur
        self._wnorm = [float(x) for x in state["weight_norms"]]
        self._tau_prev = [float(x) for x in state["tau_prev"]]
        self._held_f2 = [float(x) for x in state["held_f2"]]
        self._held_tau = [float(x) for x in state["held_tau"]]
        self._held_nn = [float(x) for x in state["held_nn"]]
        self._held_zz = [float(x) for x in state["held_zz"]]
        ww = [float(x) for x in state["held_ww"]]
        exact = [float(np.add.reduce(row * row)) for row in W]
        for k in range(4):
            if not abs(ww[k] - exact[k]) <= 1e-9 * exact[k]:
                ww[k] = exact[k]
                self._wnorm[k] = math.sqrt(exact[k])
        self._held_ww = ww
        self._held_valid = bool(state["held_valid"])
        self._fresh = bool(state.get("fresh", False))
        self.set_sample_period(float(state.get("sample_period", 0.0)))
        if "diagnostics" in state:
            self._diag_row = [float(x) for x in state["diagnostics"]]
            self.tau = tuple(float(x) for x in state["tau"])
            self.barrier_status = int(state["barrier_status"])
            self.barrier_message = str(state["barrier_message"])
        if self._fresh:
            # psi.Z must belong to the restored weights
            self._held_nn = self._gram_of(cur)[:4]

    def reset(self) -> None:
        """Zero weights (Section 4.1 initial weights), tau_prev = 0, no held quantities."""
        for b in self._bufs:
            b[...] = 0.0
        self._pending = False
        self._Mv = [0.0] * 8
        self._zbuf = self._cur
        self._wnorm = [0.0, 0.0, 0.0, 0.0]
        self._tau_prev = [0.0, 0.0]
        self._held_f2 = [0.0, 0.0]
        self._held_tau = [0.0, 0.0]
        self._held_nn = [0.0, 0.0, 0.0, 0.0]
        self._held_zz = [0.0, 0.0, 0.0, 0.0]
        self._held_ww = [0.0, 0.0, 0.0, 0.0]
        self._held_valid = False
        self._fresh = False
        self.set_sample_period(0.0)
        self.tau = (0.0, 0.0)
        self._diag_row = [0.0] * 14
        self.barrier_status = 0
        self.barrier_message = ""

    def diagnostics(self) -> dict:
        """Copies of the diagnostics of the last compute (convenience, allocates)."""
        return {
            "f1": self.f1, "f2": self.f2, "lambda1": self.lambda1,
            "dlambda1": self.dlambda1, "barrier_L1": self.barrier_L1,
            "nn_dynamics": self.nn_dynamics, "nn_deadzone": self.nn_deadzone,
            "weight_norm": tuple(self._wnorm[:2]), "weight_tau_norm": tuple(self._wnorm[2:]),
            "tau": self.tau, "barrier_status": self.barrier_status,
            "barrier_message": self.barrier_message,
        }
