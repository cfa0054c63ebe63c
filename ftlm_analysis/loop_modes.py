"""The lightly damped modes of a closed loop: what an input shaper for that loop must cancel.

A shaper designed for the plant's clamped-hub modes (ftlm_plant.dynamics.clamped_hub_modes)
cancels the ringing only if the controller holds the hubs to their references, as a tightly
tracking law does. A softer loop rings at its own modes, so each controller deserves the
shaper of its own closed loop. Two ways to find them:

* :func:`linearised_psf_modes`, for PSF (paper eq. 73, tau = -K1 e - K2 e'): the plant
  linearised at q = q' = 0 (ftlm_plant.dynamics.linearisation, the damping matrix) closed by
  the PSF gains, the deadzone taken at its slope 1 outside its band (it passes
  tau - b_r: during a move the torque is outside the band; the band only shifts it). The
  eigenvalues of ``[[0, I], [-M0^-1 (K + B K1 S), -M0^-1 (D + B K2 S)]]`` (B: torque to the hub
  coordinates, S = B^T) give per complex pair omega_n = |lambda|, zeta = -Re(lambda) / |lambda|;
  pairs with zeta >= ``max_damping`` barely ring and are left out (on the rig set: the
  39 rad/s hub mode, zeta 0.99). The sensor models (encoder, velocity filters) are not in it.
* :func:`identified_modes`, for any law (the fixed-time law has no linearisation at the
  origin: its fractional powers have unbounded slope there): a least-squares linear predictor
  of the deflections' free decay, after each rest of the reference begins, whose poles are the
  loop's modes (Prony's method on both links at once: one set of poles for the coupled loop).
"""
from __future__ import annotations

import math

import numpy as np

from .metrics import REST_FRACTION, _moving, transitions

MAX_DAMPING = 0.7


def linearised_psf_modes(plant_params, K1, K2, max_damping: float = MAX_DAMPING) -> list[tuple[float, float]]:
    """``[(omega_n, zeta), ...]`` ascending, of the PSF closed loop linearised at rest (module doc)."""
    from ftlm_plant.dynamics import damping_matrix, linearisation, model_constants

    c = model_constants(plant_params)
    m0, k = linearisation(c)
    d = damping_matrix(c)
    b = np.zeros((4, 2))
    b[0, 0] = b[2, 1] = 1.0            # motor i acts on theta_i (generalised_forces)
    k1, k2 = np.diag([float(v) for v in K1]), np.diag([float(v) for v in K2])
    first_order = np.block([[np.zeros((4, 4)), np.eye(4)],
                            [-np.linalg.solve(m0, k + b @ k1 @ b.T), -np.linalg.solve(m0, d + b @ k2 @ b.T)]])
    modes = []
    for lam in np.linalg.eigvals(first_order):
        if lam.imag > 0.0:
            omega = float(abs(lam))
            zeta = float(-lam.real / omega)
            if zeta < max_damping:
                modes.append((omega, zeta))
    return sorted(modes)


def identified_modes(time, alpha, reference_velocity, order: int = 4, decimation: int = 10,
                     skip_s: float = 0.3, max_damping: float = MAX_DAMPING) -> list[tuple[float, float]]:
    """``[(omega_n, zeta), ...]`` ascending, identified from one run's deflections ``alpha``
    (2, n) [any unit] on a reference whose velocities are ``reference_velocity`` (2, n): from
    ``skip_s`` after each rest begins to the next transition, sampled every ``decimation``
    samples, alpha[k] = sum_i a_i alpha[k - i] (i = 1..order) fitted by least squares over both
    links and every rest; the complex roots z of the predictor give s = ln(z) / T."""
    time = np.asarray(time, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    rows, rhs = [], []
    for j in range(2):
        velocity = np.asarray(reference_velocity[j], dtype=float)
        moving = _moving(velocity, REST_FRACTION)
        bounds = transitions(time, velocity) + [len(time)]
        for begin, end in zip(bounds, bounds[1:]):
            moves = np.flatnonzero(moving[begin:end])
            rest = begin + (int(moves[-1]) + 1 if moves.size else 0)
            if rest >= end:
                continue
            first = int(np.searchsorted(time, time[rest] + skip_s))
            for link in range(2):
                x = alpha[link][first:end:decimation]
                for k in range(order, len(x)):
                    rows.append(x[k - order:k][::-1])
                    rhs.append(x[k])
    if len(rows) < 4 * order:
        raise ValueError(f"identified_modes: {len(rows)} samples of free decay, need >= {4 * order}")
    coefficients = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    period = float(time[1] - time[0]) * decimation
    modes = []
    for z in np.roots(np.concatenate(([1.0], -coefficients))):
        if z.imag > 0.0:
            s = np.log(complex(z)) / period
            omega = abs(s)
            zeta = -s.real / omega
            if 0.0 < zeta < max_damping and omega < math.pi / period:   # below Nyquist
                modes.append((float(omega), float(zeta)))
    return sorted(modes)
