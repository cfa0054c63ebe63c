"""Fixed-time settling-time bounds (paper Lemma 5 / eq. 8 and Theorem 1 / eqs. 54, 63-67).

Reading (stated in docs/controller.md):

* eq. 8: for L' <= -Phi L^c - Lambda L^d with Phi, Lambda > 0, c > 1, 0 < d < 1,
  T_max = 1/(Phi (c - 1)) + 1/(Lambda (1 - d)).
* eq. 66 is eq. 7 with Lambda_lemma = phi1, d = 1/2, Phi = (1 - Lambda) phi2 / 3, c = 2,
  which gives eq. 67: T_max = 2/phi1 + 3/((1 - Lambda) phi2) (checked in the tests).
* eqs. 64-65, system-level: L = L1 + L2 + L3 + L4 sums over both joints, so each
  gain enters with its minimum over the joints. With the per-joint barrier
  (L1 = sum_i L1_i) and per-joint torque terms, sum_i K12_i L1_i^2 >= min K12 L1^2 / n
  and sum_i K22_i (f2_i^2/2)^2 >= min K22 (f2^T f2 / 2)^2 / n (Lemma 2, n = n_joints),
  while the square-root terms keep min K11, min K21 (Lemma 1). n_joints = 1 gives the
  paper's printed formula.
      phi1 = min{K11, K21 / sqrt(lambda_max(J)), K31, K41}
      phi2 = min{K12 / n, K22 / (n lambda_max(J)^2), K32 / M, K42 / M}
  with M = the number of weight vectors per network (the paper's N + 2; 2 here).
* K31 = min_i sqrt(2) (2 |psi*_i|^2 + sigma_i) / sqrt(lambda_max(Gamma_i^-1)) (eq. 46) with
  Gamma_i = Gamma_i I: sqrt(2) (2 |psi*_i|^2 + sigma_i) sqrt(Gamma_i). The optimal weights
  psi* are unknown; the default |psi*| = 0 is the sigma-only lower bound of K31.
  K32 = min_i 4 (1 - 9/4 kappa1^(4/3) - 1/(4 kappa2^4)) Gamma_i^2 (eq. 47); kappa1,
  kappa2 default to 0.25 and 1.5 (margin 0.597 > 0, eq. 53). Same for K41, K42 with
  psi_tau*, sigma_tau, Gamma_tau (eqs. 50-51).
* lambda_max(J): the largest eigenvalue of the plant's (joint-space) mass matrix over
  the workspace, supplied by the caller. The bound holds only for the residual set
  of eq. 59 and with Lambda in (0, 1) chosen so that C <= Lambda phi2 L^2 / 3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .gains import FixedTimeGains

__all__ = ["lemma5_settling_time", "kappa_margin", "SettlingBound", "fixed_time_settling_bound"]


def lemma5_settling_time(Phi: float, Lambda: float, c: float, d: float) -> float:
    """Eq. 8: T_max = 1/(Phi (c - 1)) + 1/(Lambda (1 - d))."""
    if not (Phi > 0 and Lambda > 0 and c > 1 and 0 < d < 1):
        raise ValueError(f"eq. 8 needs Phi > 0, Lambda > 0, c > 1, 0 < d < 1; got "
                         f"Phi={Phi!r}, Lambda={Lambda!r}, c={c!r}, d={d!r}")
    return 1.0 / (Phi * (c - 1.0)) + 1.0 / (Lambda * (1.0 - d))


def kappa_margin(kappa1: float, kappa2: float) -> float:
    """Eq. 53: 1 - 9/4 kappa1^(4/3) - 1/(4 kappa2^4); must be > 0."""
    return 1.0 - 2.25 * kappa1 ** (4.0 / 3.0) - 1.0 / (4.0 * kappa2 ** 4)


@dataclass(frozen=True)
class SettlingBound:
    T_max: float
    phi1: float
    phi2: float
    Lambda: float
    parts_phi1: dict
    parts_phi2: dict
    term_sqrt: float      # 2/phi1
    term_quartic: float   # 3/((1 - Lambda) phi2)


def fixed_time_settling_bound(gains: FixedTimeGains, lambda_max_J: float, Lambda: float = 0.5, *,
                              psi_star_norm=(0.0, 0.0), psi_tau_star_norm=(0.0, 0.0),
                              kappa1: float = 0.25, kappa2: float = 1.5,
                              n_joints: int = 2, n_weight_vectors: int = 2) -> SettlingBound:
    """Eqs. 54/67 with phi1, phi2 from eqs. 64-65 (reading in the module doc)."""
    if not (lambda_max_J > 0 and math.isfinite(lambda_max_J)):
        raise ValueError(f"lambda_max_J = {lambda_max_J!r}: must be finite and > 0 [kg m^2]")
    if not 0 < Lambda < 1:
        raise ValueError(f"Lambda = {Lambda!r}: must be in (0, 1)")
    m = kappa_margin(kappa1, kappa2)
    if not m > 0:
        raise ValueError(f"kappa1 = {kappa1!r}, kappa2 = {kappa2!r} violate eq. 53 (margin {m:.4g} <= 0)")
    g = gains
    K31 = min(math.sqrt(2.0) * (2 * p * p + s) * math.sqrt(G)
              for p, s, G in zip(psi_star_norm, g.pair("sigma"), g.pair("Gamma")))
    K41 = min(math.sqrt(2.0) * (2 * p * p + s) * math.sqrt(G)
              for p, s, G in zip(psi_tau_star_norm, g.pair("sigma_tau"), g.pair("Gamma_tau")))
    K32 = min(4.0 * m * G * G for G in g.pair("Gamma"))
    K42 = min(4.0 * m * G * G for G in g.pair("Gamma_tau"))
    p1 = {"K11": min(g.pair("K11")),
          "K21/sqrt(lambda_max)": min(g.pair("K21")) / math.sqrt(lambda_max_J),
          "K31": K31, "K41": K41}
    p2 = {"K12/n": min(g.pair("K12")) / n_joints,
          "K22/(n lambda_max^2)": min(g.pair("K22")) / (n_joints * lambda_max_J ** 2),
          "K32/M": K32 / n_weight_vectors, "K42/M": K42 / n_weight_vectors}
    phi1 = min(p1.values())
    phi2 = min(p2.values())
    a = 2.0 / phi1
    b = 3.0 / ((1.0 - Lambda) * phi2)
    return SettlingBound(a + b, phi1, phi2, Lambda, p1, p2, a, b)
