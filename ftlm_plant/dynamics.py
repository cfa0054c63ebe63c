"""Equations of motion of the lumped FTLM model (paper eq. 1, plant notes).

Generalised coordinates ``q = [theta1, alpha1, theta2, alpha2]``::

    phi1 = theta1 + alpha1              absolute angle of link 1
    chi2 = phi1 + theta2                absolute angle of hub 2
    phi2 = phi1 + theta2 + alpha2       absolute angle of link 2
    psi  = theta2 + alpha2              elbow angle (phi2 - phi1)

Energies (plant notes, "Energies")::

    T = 1/2 J_hub1 theta1'^2 + 1/2 A phi1'^2 + 1/2 J_hub2 chi2'^2
        + 1/2 J2 phi2'^2 + h cos(psi) phi1' phi2'
    V = 1/2 Ks1 alpha1^2 + 1/2 Ks2 alpha2^2

    A  = J_link1 + (m_elbow + m_link2 + m_payload) L1^2
    J2 = J_link2 + m_payload L2^2
    h  = L1 (m_link2 lc2 + m_payload L2)

Lagrange's equations give paper eq. 1 in the form

    M(q) q'' + C(q, q') + D q' + K q = [N(tau1), 0, N(tau2), 0]

with D = diag(B1, B_link1, B2, B_link2), K = diag(0, Ks1, 0, Ks2).  The
derivation is written out in docs/plant.md.

Two implementations of q'' are provided:

* the *reference* one (:func:`mass_matrix`, :func:`coriolis_centripetal`,
  :func:`accelerations`), numpy arrays and ``numpy.linalg.solve``, written
  entry by entry from the Lagrangian -- for tests and analysis;
* the *fast* one (:func:`make_fast_accelerations`), Python floats only.  It
  uses the factorisation ``M = S^T Dm S`` where ``S`` maps q' to the
  absolute rates ``w = [theta1', phi1', chi2', phi2']`` (lower triangular of
  ones) and ``Dm`` is diagonal except for the (phi1, phi2) 2x2 block
  ``[[A, h cos psi], [h cos psi, J2]]``.  Solving ``M q'' = f`` is then
  ``y = S^-T f`` (differences), a 2x2 solve, ``q'' = S^-1 z`` (differences).
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple, Tuple

import numpy as np

from .parameters import PlantParameters

__all__ = [
    "ModelConstants",
    "model_constants",
    "mass_matrix",
    "coriolis_centripetal",
    "stiffness_matrix",
    "damping_matrix",
    "generalised_forces",
    "accelerations",
    "make_fast_accelerations",
    "energy",
    "tip_position",
    "linearisation",
    "natural_frequencies",
    "clamped_hub_modes",
]


class ModelConstants(NamedTuple):
    """Lumped constants entering the equations of motion (derived from
    :class:`PlantParameters` by :func:`model_constants`)."""

    J_hub1: float   # kg m^2
    A: float        # kg m^2, everything moving with phi1 (about joint 1)
    J_hub2: float   # kg m^2
    J2: float       # kg m^2, link 2 (+ payload) about joint 2
    h: float        # kg m^2, coupling amplitude of h cos(psi)
    Ks1: float      # N m/rad
    Ks2: float      # N m/rad
    B1: float       # N m s/rad, hub 1 on theta1'
    B_link1: float  # N m s/rad, link 1 on alpha1'
    B2: float       # N m s/rad, hub 2 on theta2'
    B_link2: float  # N m s/rad, link 2 on alpha2'
    L1: float       # m
    L2: float       # m


def model_constants(params: PlantParameters) -> ModelConstants:
    """A, J2, h of the plant notes and the other constants of the model."""
    m_beyond_1 = params.m_elbow + params.m_link2 + params.m_payload
    return ModelConstants(
        J_hub1=params.J_hub1,
        A=params.J_link1 + m_beyond_1 * params.L1 ** 2,
        J_hub2=params.J_hub2,
        J2=params.J_link2 + params.m_payload * params.L2 ** 2,
        h=params.L1 * (params.m_link2 * params.lc2
                       + params.m_payload * params.L2),
        Ks1=params.Ks1, Ks2=params.Ks2,
        B1=params.B1, B_link1=params.B_link1,
        B2=params.B2, B_link2=params.B_link2,
        L1=params.L1, L2=params.L2,
    )


# --------------------------------------------------------------------------
# Reference implementation (numpy)
# --------------------------------------------------------------------------

def mass_matrix(q, c: ModelConstants) -> np.ndarray:
    """M(q), 4x4 symmetric positive definite; depends on q only through
    ``hc = h cos(psi)``, psi = theta2 + alpha2 (docs/plant.md, "M(q)")."""
    hc = c.h * math.cos(q[2] + q[3])
    J2, Jh2 = c.J2, c.J_hub2
    m_11 = c.A + Jh2 + J2 + 2.0 * hc   # rows theta1/alpha1 share phi1'
    m_02 = Jh2 + J2 + hc
    m_03 = J2 + hc
    return np.array([
        [c.J_hub1 + m_11, m_11, m_02, m_03],
        [m_11, m_11, m_02, m_03],
        [m_02, m_02, Jh2 + J2, J2],
        [m_03, m_03, J2, J2],
    ])


def coriolis_centripetal(q, dq, c: ModelConstants) -> np.ndarray:
    """C(q, q') = M'(q) q' - dT/dq (docs/plant.md, "Coriolis").

    With s = h sin(psi), phi1' = theta1' + alpha1', psi' = theta2' + alpha2',
    phi2' = phi1' + psi'::

        C = [-s psi'(phi1' + phi2'), -s psi'(phi1' + phi2'),
              s phi1'^2,              s phi1'^2]
    """
    s = c.h * math.sin(q[2] + q[3])
    dphi1 = dq[0] + dq[1]
    dpsi = dq[2] + dq[3]
    dphi2 = dphi1 + dpsi
    first = -s * dpsi * (dphi1 + dphi2)
    second = s * dphi1 * dphi1
    return np.array([first, first, second, second])


def stiffness_matrix(c: ModelConstants) -> np.ndarray:
    """K = diag(0, Ks1, 0, Ks2): dV/dq = K q."""
    return np.diag([0.0, c.Ks1, 0.0, c.Ks2])


def damping_matrix(c: ModelConstants) -> np.ndarray:
    """D = diag(B1, B_link1, B2, B_link2): hub viscous damping on the hub
    rates theta1', theta2' (theta2' is the rate of motor 2 relative to its
    stator on link 1), structural damping on the deflection rates."""
    return np.diag([c.B1, c.B_link1, c.B2, c.B_link2])


def generalised_forces(joint_torque1: float, joint_torque2: float
                       ) -> np.ndarray:
    """Generalised forces of the applied joint torques N(tau1), N(tau2)
    (paper eq. 1 right-hand side): motor i does work on theta_i only."""
    return np.array([joint_torque1, 0.0, joint_torque2, 0.0])


def accelerations(q, dq, joint_torque1: float, joint_torque2: float,
                  c: ModelConstants) -> np.ndarray:
    """q'' from M q'' = Q - C - D q' - K q (reference, numpy solve)."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    rhs = (generalised_forces(joint_torque1, joint_torque2)
           - coriolis_centripetal(q, dq, c)
           - damping_matrix(c) @ dq
           - stiffness_matrix(c) @ q)
    return np.linalg.solve(mass_matrix(q, c), rhs)


def energy(q, dq, c: ModelConstants) -> Tuple[float, float]:
    """(T, V): kinetic energy 1/2 q'^T M(q) q' and spring energy."""
    dq = np.asarray(dq, dtype=float)
    kinetic = 0.5 * float(dq @ mass_matrix(q, c) @ dq)
    potential = 0.5 * (c.Ks1 * q[1] ** 2 + c.Ks2 * q[3] ** 2)
    return kinetic, potential


def tip_position(q, c: ModelConstants) -> Tuple[float, float]:
    """(x, y) of the tip of link 2 in the base frame, from the absolute link
    angles phi1 = theta1 + alpha1, phi2 = phi1 + theta2 + alpha2 (links
    rigid between hub and tip in the lumped model)."""
    phi1 = q[0] + q[1]
    phi2 = phi1 + q[2] + q[3]
    return (c.L1 * math.cos(phi1) + c.L2 * math.cos(phi2),
            c.L1 * math.sin(phi1) + c.L2 * math.sin(phi2))


def linearisation(c: ModelConstants) -> Tuple[np.ndarray, np.ndarray]:
    """(M0, K): mass matrix at q = 0 and stiffness.  At q = q' = 0 the
    Coriolis vector is quadratic in q' and drops out of the linearisation."""
    return mass_matrix(np.zeros(4), c), stiffness_matrix(c)


def natural_frequencies(c: ModelConstants) -> np.ndarray:
    """Undamped natural angular frequencies [rad/s] of the two flexible
    modes with free hubs (generalised eigenproblem K v = w^2 M0 v; the two
    zero eigenvalues are the rigid-body modes and are dropped), ascending.

    M0 is symmetric positive definite, so with M0 = L L^T (Cholesky) the problem is the
    symmetric standard one L^-1 K L^-T u = w^2 u (numpy alone: no scipy in the core install)."""
    m0, k = linearisation(c)
    lower_inverse = np.linalg.inv(np.linalg.cholesky(m0))
    symmetric = lower_inverse @ k @ lower_inverse.T
    w2 = np.linalg.eigvalsh(0.5 * (symmetric + symmetric.T))
    return np.sqrt(np.clip(np.sort(w2)[2:], 0.0, None))


def clamped_hub_modes(params: PlantParameters, elbow_angle: float = 0.0
                      ) -> list[tuple[float, float]]:
    """Flexible modes with both hubs clamped: ``[(omega_n, zeta), ...]``,
    ascending omega_n [rad/s], damping ratio zeta [1].

    These are the modes an input shaper on the hub references must cancel:
    a controller that tracks its hub references tightly makes the hubs move
    as commanded, and the links then ring as the plant with the hubs held.

    Hubs clamped means theta1 = theta2 = const (theta2 is relative to link 1,
    so hub 2 turns with the tip of link 1).  The alpha rows of paper eq. 1,
    linearised at the elbow angle psi = theta2 + alpha2 (Coriolis terms are
    quadratic in the rates and drop out), are::

        M_a alpha'' + D_a alpha' + K_a alpha = -M_at theta''

        M_a = [[A + J_hub2 + J2 + 2 h cos(psi), J2 + h cos(psi)],
               [J2 + h cos(psi),                J2             ]]
        D_a = diag(B_link1, B_link2),   K_a = diag(Ks1, Ks2)

    (M_a and M_at: the alpha rows of :func:`mass_matrix`; A, J2, h:
    :func:`model_constants`).  The damping is not proportional, so the modes
    are the eigenvalues lambda of the first-order form
    ``[[0, I], [-M_a^-1 K_a, -M_a^-1 D_a]]``; each complex pair
    lambda = -zeta omega_n +- i omega_n sqrt(1 - zeta^2) gives
    ``omega_n = |lambda|`` and ``zeta = -Re(lambda) / |lambda|``.  A mode
    whose eigenvalues are real (overdamped) does not ring and is left out.

    Default plant: 8.291 rad/s with zeta = 0.0258 and 18.55 rad/s with
    zeta = 0.260 (docs/controller.md, "Input shaping").
    """
    c = model_constants(params)
    q = np.array([0.0, 0.0, elbow_angle, 0.0])
    alpha = [1, 3]
    m_a = mass_matrix(q, c)[np.ix_(alpha, alpha)]
    d_a = damping_matrix(c)[np.ix_(alpha, alpha)]
    k_a = stiffness_matrix(c)[np.ix_(alpha, alpha)]
    first_order = np.block([[np.zeros((2, 2)), np.eye(2)],
                            [-np.linalg.solve(m_a, k_a), -np.linalg.solve(m_a, d_a)]])
    modes = []
    for lam in np.linalg.eigvals(first_order):
        if lam.imag > 0.0:
            omega_n = float(abs(lam))
            # max: without damping, rounding leaves Re(lambda) ~ +-1e-16 omega_n
            modes.append((omega_n, max(0.0, float(-lam.real / omega_n))))
    return sorted(modes)


# --------------------------------------------------------------------------
# Fast implementation (Python floats, closed form)
# --------------------------------------------------------------------------

AccelerationFunction = Callable[..., Tuple[float, float, float, float]]


def make_fast_accelerations(c: ModelConstants) -> AccelerationFunction:
    """Return ``f(alpha1, theta2, alpha2, dtheta1, dalpha1, dtheta2, dalpha2,
    joint_torque1, joint_torque2) -> (ddtheta1, ddalpha1, ddtheta2,
    ddalpha2)``, equal to :func:`accelerations` (theta1 does not enter: the
    model is invariant under base rotation).

    Closed form via ``M = S^T Dm S`` (module docstring); Python floats only,
    no allocation besides the returned tuple.
    """
    inv_J_hub1 = 1.0 / c.J_hub1
    inv_J_hub2 = 1.0 / c.J_hub2
    A, J2, h = c.A, c.J2, c.h
    Ks1, Ks2 = c.Ks1, c.Ks2
    B1, B2, B_link1, B_link2 = c.B1, c.B2, c.B_link1, c.B_link2
    cos, sin = math.cos, math.sin

    def fast_accelerations(alpha1, theta2, alpha2, dtheta1, dalpha1,
                           dtheta2, dalpha2, joint_torque1, joint_torque2):
        psi = theta2 + alpha2
        hc = h * cos(psi)
        s = h * sin(psi)
        dphi1 = dtheta1 + dalpha1
        dpsi = dtheta2 + dalpha2
        centripetal = s * dphi1 * dphi1
        # spring + structural-damping torques of each link (act on alpha)
        link1 = Ks1 * alpha1 + B_link1 * dalpha1
        link2 = Ks2 * alpha2 + B_link2 * dalpha2
        hub2 = joint_torque2 - B2 * dtheta2
        # y = S^-T f, f = Q - C - D q' - K q
        y_hub1 = joint_torque1 - B1 * dtheta1 + link1
        y_phi1 = (-link1 - hub2
                  + s * dpsi * (dphi1 + dphi1 + dpsi) + centripetal)
        y_hub2 = hub2 + link2
        y_phi2 = -link2 - centripetal
        # z = Dm^-1 y (absolute accelerations)
        inv_det = 1.0 / (A * J2 - hc * hc)
        dd_hub1 = y_hub1 * inv_J_hub1
        dd_phi1 = (J2 * y_phi1 - hc * y_phi2) * inv_det
        dd_phi2 = (A * y_phi2 - hc * y_phi1) * inv_det
        dd_hub2 = y_hub2 * inv_J_hub2
        # q'' = S^-1 z
        return (dd_hub1, dd_phi1 - dd_hub1, dd_hub2 - dd_phi1,
                dd_phi2 - dd_hub2)

    return fast_accelerations
