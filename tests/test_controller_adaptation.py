"""Adaptation laws (eqs. 32-33): the backward-Euler step against the continuous law."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftlm_controller import FixedTimeController, FixedTimeGains, gaussian_rbf
from ftlm_controller.fixed_time import _cubic_root, implicit_leakage_step


def rhs(gamma, sigma, b):
    return lambda t, p: -gamma * (b + p * (p @ p) + sigma * p)


def exact(psi0, b, gamma, sigma, dt):
    sol = solve_ivp(rhs(gamma, sigma, b), (0, dt), psi0, method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


def test_cubic_root():
    for c, a, q in [(1e-3, 1.0008, 5.0), (10.0, 2.0, 1e-9), (0.0, 1.5, 3.0), (1e5, 1.0, 1e7), (1e-3, 1.0, 0.0)]:
        r = _cubic_root(c, a, q)
        assert r >= 0
        assert c * r ** 3 + a * r == pytest.approx(q, rel=1e-13, abs=1e-300)


def test_one_step_agrees_with_continuous_law_first_order():
    rng = np.random.default_rng(0)
    S = rng.uniform(-1, 1, 8)
    Z = gaussian_rbf(S, 4.0)
    psi0 = 0.05 * rng.normal(size=256)
    gamma, sigma, f2 = 100.0, 0.8, -0.7
    errs = []
    for dt in (1e-4, 5e-5, 2.5e-5):
        num = implicit_leakage_step(psi0, Z * f2, gamma, sigma, dt)
        ref = exact(psi0, Z * f2, gamma, sigma, dt)
        change = np.linalg.norm(ref - psi0)
        errs.append(np.linalg.norm(num - ref))
        assert errs[-1] < 0.02 * change          # agrees with the continuous law
    # local error O(dt^2): halving dt divides the one-step error by about 4
    assert 3.5 < errs[0] / errs[1] < 4.5 and 3.5 < errs[1] / errs[2] < 4.5


def test_many_steps_converge_to_continuous_solution():
    rng = np.random.default_rng(1)
    Z = gaussian_rbf(rng.uniform(-1, 1, 8), 2.0)
    psi0 = rng.normal(size=256) * 0.1
    gamma, sigma, f2, T = 100.0, 0.5, 3.0, 0.005
    ref = exact(psi0, Z * f2, gamma, sigma, T)
    errs = []
    for n in (20, 40, 80):
        p = psi0.copy()
        for _ in range(n):
            p = implicit_leakage_step(p, Z * f2, gamma, sigma, T / n)
        errs.append(np.linalg.norm(p - ref))
    assert errs[2] < 0.01 * np.linalg.norm(ref - psi0)
    assert 1.7 < errs[0] / errs[1] < 2.3 and 1.7 < errs[1] / errs[2] < 2.3   # first order globally


def test_stiff_case_bounded_monotone_and_equilibrium():
    """Gamma = 100, dt = 1e-3, large f2: forward Euler diverges, the implicit step does not."""
    rng = np.random.default_rng(2)
    Z = gaussian_rbf(rng.uniform(-1, 1, 8), 4.0)
    gamma, sigma, dt, f2 = 100.0, 0.8, 1e-3, 200.0
    b = Z * f2
    # equilibrium of the continuous law: psi* = -b / (sigma + r^2), r (sigma + r^2) = |b|
    r_star = _cubic_root(1.0, sigma, float(np.linalg.norm(b)))
    p = np.zeros(256); e = np.zeros(256)
    norms = []
    diverged = False
    for k in range(2000):
        p = implicit_leakage_step(p, b, gamma, sigma, dt)
        norms.append(np.linalg.norm(p))
        if not diverged:
            e = e - dt * gamma * (b + e * (e @ e) + sigma * e)
            diverged = not np.all(np.isfinite(e)) or np.linalg.norm(e) > 1e6
    assert diverged                                    # the problem is real
    assert np.all(np.isfinite(p))
    assert max(norms) <= r_star * (1 + 1e-12)          # never overshoots the continuous bound
    assert np.all(np.diff(norms) >= -1e-12)            # monotone approach, no period-2 cycle
    np.testing.assert_allclose(p, -b / (sigma + r_star ** 2), rtol=1e-9)


def test_controller_advance_equals_reference_step_and_bounded_with_large_f2():
    g = FixedTimeGains()
    c = FixedTimeController(g)
    rng = np.random.default_rng(3)
    dt = 1e-3
    for k in range(3000):
        th = rng.uniform(-0.5, 0.5, 2)
        dth = rng.uniform(-1, 1, 2)
        # theta_d = theta - small so S stays near the cube (the nets are active) ...
        thd = th - rng.uniform(-0.3, 0.3, 2)
        # ... and theta' far from lambda1: large f2
        before = c.get_state()
        c.compute(th, 50 * dth, thd, [0.0, 0.0], [0.0, 0.0])
        Zs = gaussian_rbf(np.r_[th, 50 * dth, c.lambda1, c.dlambda1], g.xi_1)
        c.advance(dt)
        after = c.get_state()
        if k % 500 == 0:
            for i in (0, 1):
                ref = implicit_leakage_step(before["psi"][i], Zs * c.f2[i], g.pair("Gamma")[i],
                                            g.pair("sigma")[i], dt)
                np.testing.assert_allclose(after["psi"][i], ref, rtol=1e-9, atol=1e-15)
        assert np.all(np.isfinite(after["psi"])) and np.all(np.isfinite(after["psi_tau"]))
    # |psi_i| (sigma + |psi_i|^2) <= max |Z| |f2| = 16 * max|f2| bounds the weights
    assert np.all(c.weight_norm < 20.0) and np.all(c.weight_tau_norm < 20.0)
    np.testing.assert_allclose(c.weight_norm, np.linalg.norm(c.weights, axis=1), rtol=1e-9)
