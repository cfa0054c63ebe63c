"""Fixed-time law (eqs. 12-15, 22), PSF (eq. 73), barrier guard, state, gains."""
import math

import numpy as np
import pytest

from ftlm_controller import (BarrierViolation, FixedTimeController, FixedTimeGains, GainError,
                             PSFController, PSFGains, gaussian_rbf, virtual_control)
from ftlm_controller.fixed_time import BARRIER_SATURATION_FRACTION, barrier

G = FixedTimeGains()
ARGS1 = dict(k_b=G.k_b_1, K11=G.K11_1, K12=G.K12_1, mu=G.mu_1, vartheta1=G.vartheta1_1, dtheta_d=0.3)


def lam14_direct(f1, k_b, K11, K12, mu, vartheta1, dtheta_d):
    """Eq. 14 written literally (valid away from f1 = 0)."""
    D = max(f1 * f1, vartheta1)
    L1 = 0.5 * math.log(k_b ** 2 / (k_b ** 2 - f1 * f1))
    g = f1 * (k_b ** 2 - f1 * f1) / D
    return -K11 * g * L1 ** 0.5 - K12 * g * L1 ** 2 + dtheta_d - (0.5 + mu) * f1


@pytest.mark.parametrize("f1", [0.0, 1e-300, -1e-300, 1e-12, -1e-12, 1e-6, -1e-6])
def test_lambda1_finite_and_continuous_at_zero(f1):
    lam, dlam, L1 = virtual_control(f1, **ARGS1)
    assert math.isfinite(lam) and math.isfinite(dlam) and math.isfinite(L1)
    lam0, dlam0, _ = virtual_control(0.0, **ARGS1)
    assert lam0 == ARGS1["dtheta_d"]                    # lambda1(0) = theta_d'
    # near 0 the barrier terms are O(f1 |f1|): K11 k_b / (sqrt2 vartheta1) f1 |f1| + ...
    c2 = 2 * ARGS1["K11"] * ARGS1["k_b"] / (math.sqrt(2) * ARGS1["vartheta1"])
    assert abs(lam - lam0 + (0.5 + ARGS1["mu"]) * f1) <= c2 * f1 * f1 + 4 * math.ulp(lam0)
    # d lambda1 / d f1 is continuous at 0 with value -(1/2 + mu)
    assert abs(dlam + (0.5 + ARGS1["mu"])) <= 2 * c2 * abs(f1) + 1e-300
    assert dlam0 == -(0.5 + ARGS1["mu"])


def test_lambda1_matches_literal_eq14_and_derivative_matches_fd():
    for f1 in np.concatenate([np.linspace(-0.59, -0.011, 37), np.linspace(0.011, 0.59, 37),
                              np.linspace(-0.099, 0.099, 41)]):
        f1 = float(f1)
        if f1 == 0.0:
            continue
        lam, dlam, L1 = virtual_control(f1, **ARGS1)
        assert lam == pytest.approx(lam14_direct(f1, **ARGS1), rel=1e-10, abs=1e-12)
        assert L1 == pytest.approx(0.5 * math.log(0.36 / (0.36 - f1 * f1)), rel=1e-12)
        if abs(abs(f1) - math.sqrt(ARGS1["vartheta1"])) > 1e-4:
            h = 1e-7
            fd = (virtual_control(f1 + h, **ARGS1)[0] - virtual_control(f1 - h, **ARGS1)[0]) / (2 * h)
            assert dlam == pytest.approx(fd, rel=1e-5, abs=1e-5)


def test_lambda1_continuous_across_vartheta1_switch_and_derivative_jump_finite():
    s = math.sqrt(ARGS1["vartheta1"])
    for sign in (1.0, -1.0):
        below = virtual_control(sign * s * (1 - 1e-12), **ARGS1)
        at = virtual_control(sign * s, **ARGS1)
        above = virtual_control(sign * s * (1 + 1e-12), **ARGS1)
        assert abs(below[0] - at[0]) < 1e-9 and abs(above[0] - at[0]) < 1e-9
        # derivative: bounded one-sided values, jump equals the kink of D = max(f1^2, vartheta1)
        kb2 = ARGS1["k_b"] ** 2
        L1 = barrier(s, ARGS1["k_b"])
        K11, K12 = ARGS1["K11"], ARGS1["K12"]
        dg_in = (kb2 - 3 * s * s) / (s * s)
        dg_out = -kb2 / (s * s) - 1.0
        expected_jump = -(K11 * math.sqrt(L1) + K12 * L1 * L1) * (dg_out - dg_in)
        assert math.isfinite(below[1]) and math.isfinite(above[1])
        assert above[1] - below[1] == pytest.approx(expected_jump, rel=1e-6)


def test_dlambda1_along_trajectory_in_controller():
    c = FixedTimeController()
    th, dth, thd, dthd, ddthd = [0.05, -0.01], [0.2, -0.1], [0.01, 0.0], [0.1, 0.05], [0.5, -0.3]
    c.compute(th, dth, thd, dthd, ddthd)
    for i, pre in ((0, "_1"), (1, "_2")):
        kw = dict(k_b=getattr(G, "k_b" + pre), K11=getattr(G, "K11" + pre), K12=getattr(G, "K12" + pre),
                  mu=getattr(G, "mu" + pre), vartheta1=getattr(G, "vartheta1" + pre), dtheta_d=dthd[i])
        lam, dl, _ = virtual_control(th[i] - thd[i], **kw)
        assert c.lambda1[i] == lam
        assert c.dlambda1[i] == pytest.approx(dl * (dth[i] - dthd[i]) + ddthd[i], rel=1e-14)


def _tau_direct(c, th, dth, thd, dthd, ddthd, psi, psi_tau, tau_prev):
    """Eq. 22 with the corrected sign, independently from numpy formulas."""
    g = c.gains
    lam = np.array(c.lambda1)
    dlam = np.array(c.dlambda1)
    f1 = np.array(th) - np.array(thd)
    f2 = np.array(dth) - lam
    S = np.r_[th, dth, lam, dlam]
    St = np.r_[tau_prev, th, dth, lam]
    out = []
    for i, j in ((0, "_1"), (1, "_2")):
        kb, K21, K22, v2 = (getattr(g, n + j) for n in ("k_b", "K21", "K22", "vartheta2"))
        xi, xit = getattr(g, "xi" + j), getattr(g, "xi_tau" + j)
        sg = f2[i] / abs(f2[i]) if f2[i] ** 2 >= v2 else f2[i] / math.sqrt(v2)
        K21_term = K21 * sg / math.sqrt(2)
        out.append(-(0.5 / (kb ** 2 - f1[i] ** 2) + 1) * f2[i]
                   + psi[i] @ gaussian_rbf(S, xi) + psi_tau[i] @ gaussian_rbf(St, xit)
                   - K21_term - K22 / 4 * f2[i] * abs(f2[i]) ** 2)
    return np.array(out)


@pytest.mark.parametrize("xi2", [4.0, 3.0])   # shared and per-joint basis paths
def test_torque_is_eq22_sign_corrected(xi2):
    rng = np.random.default_rng(1)
    c = FixedTimeController(FixedTimeGains(xi_2=xi2))
    c.compute([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    st = c.get_state()
    st["psi"] = rng.normal(size=(2, 256))                  # non-trivial weights
    st["psi_tau"] = rng.normal(size=(2, 256))
    st["tau_prev"] = np.array([0.7, -0.4])
    c.set_state(st)
    for k in range(20):
        th = rng.uniform(-0.3, 0.3, 2); dth = rng.uniform(-4, 4, 2)
        thd = th + rng.uniform(-0.05, 0.05, 2); dthd = rng.uniform(-0.5, 0.5, 2); ddthd = rng.uniform(-1, 1, 2)
        tau = c.compute(th, dth, thd, dthd, ddthd)
        ref = _tau_direct(c, th, dth, thd, dthd, ddthd, st["psi"], st["psi_tau"], st["tau_prev"])
        np.testing.assert_allclose(tau, ref, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(c.nn_dynamics, [st["psi"][i] @ gaussian_rbf(
            np.r_[th, dth, c.lambda1, c.dlambda1], c.gains.pair("xi")[i]) for i in (0, 1)], atol=1e-12)


def test_damping_sign_opposes_f2():
    """With zero weights, tau has the sign of -f2 (the eq. 22 typo would give +f2)."""
    c = FixedTimeController()
    tau = c.compute([0.0, 0.0], [0.5, -0.5], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert c.f2[0] > 0 and tau[0] < 0
    assert c.f2[1] < 0 and tau[1] > 0


def test_compute_does_not_change_state_and_tau_prev_enters_S_tau():
    c = FixedTimeController()
    args = ([0.02, -0.01], [0.3, 0.1], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    c.compute(*args); c.advance(1e-3)
    c.compute([0.01, 0.0], [0.2, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]); c.advance(1e-3)
    s0 = c.get_state()
    t1 = c.compute(*args)
    c.compute([0.1, 0.1], [1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    t2 = c.compute(*args)
    assert np.array_equal(t1, t2)
    s1 = c.get_state()
    for k in ("psi", "psi_tau", "tau_prev"):
        assert np.array_equal(s0[k], s1[k])
    # advance remembers the last computed torque as tau_prev
    c.advance(1e-3)
    assert np.array_equal(c.tau_prev, t2)


def test_advance_requires_compute():
    c = FixedTimeController()
    with pytest.raises(RuntimeError):
        c.advance(1e-3)


def test_state_round_trip_bit_exact():
    rng = np.random.default_rng(2)
    inputs = [(rng.uniform(-0.1, 0.1, 2), rng.uniform(-1, 1, 2), rng.uniform(-0.05, 0.05, 2),
               rng.uniform(-0.2, 0.2, 2), rng.uniform(-1, 1, 2)) for _ in range(60)]
    c = FixedTimeController(FixedTimeGains(Gamma_1=500.0))
    for x in inputs[:30]:
        c.compute(*x); c.advance(1e-3)
    c.compute(*inputs[30])
    snap = c.get_state()
    out_a = []
    c.advance(1e-3)
    for x in inputs[31:]:
        out_a.append(c.compute(*x)); c.advance(1e-3)
    # restore into the same and into a fresh controller
    for target in (c, FixedTimeController(FixedTimeGains(Gamma_1=500.0))):
        target.set_state(snap)
        out_b = []
        target.advance(1e-3)
        for x in inputs[31:]:
            out_b.append(target.compute(*x)); target.advance(1e-3)
        assert all(np.array_equal(a, b) for a, b in zip(out_a, out_b))
    # snapshots are copies
    snap["psi"][...] = 123.0
    assert not np.any(c.get_state()["psi"] == 123.0)
    c.reset()
    assert not np.any(c.get_state()["psi"]) and np.array_equal(c.tau_prev, [0.0, 0.0])


def test_barrier_guard_stop():
    c = FixedTimeController(FixedTimeGains(barrier_guard=0))
    with pytest.raises(BarrierViolation, match="joint 2") as e:
        c.compute([0.0, 0.45], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert "k_b_2 = 0.4" in str(e.value) and "joint 1" not in str(e.value)
    assert c.barrier_status == 1 and "joint 2" in c.barrier_message
    with pytest.raises(BarrierViolation):                       # exactly on the barrier
        c.compute([0.6, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    c.compute([0.1, 0.1], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert c.barrier_status == 0 and c.barrier_message == ""


def test_barrier_guard_saturate():
    c = FixedTimeController(FixedTimeGains(barrier_guard=1))
    z = [0.0, 0.0]
    tau = c.compute([-0.7, 0.1], [0.0, 0.0], z, z, z)
    assert c.barrier_status == 1 and "joint 1" in c.barrier_message and "joint 2" not in c.barrier_message
    assert np.all(np.isfinite(tau)) and np.isfinite(c.barrier_L1[0])
    lim = BARRIER_SATURATION_FRACTION * 0.6
    assert c.barrier_L1[0] == pytest.approx(barrier(lim, 0.6))
    c.advance(1e-3)
    # continuity of the saturated law at k_b and inside it, and no error
    t_in = c.compute([-0.6 * (1 - 1e-9), 0.1], [0.0, 0.0], z, z, z)
    st_in = c.barrier_status
    t_on = c.compute([-0.6, 0.1], [0.0, 0.0], z, z, z)
    assert st_in == 0 and c.barrier_status == 1
    np.testing.assert_allclose(t_in, t_on, rtol=1e-6)
    # inside the band |f1| < 0.999 k_b the saturated mode is the plain law
    c0, c1 = FixedTimeController(), FixedTimeController(FixedTimeGains(barrier_guard=1))
    a = ([0.3, -0.2], [0.1, 0.2], z, z, z)
    assert np.array_equal(c0.compute(*a), c1.compute(*a))


def test_nonfinite_input_rejected():
    c = FixedTimeController()
    with pytest.raises(ValueError, match="non-finite"):
        c.compute([float("nan"), 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])


def test_psf_is_eq73():
    rng = np.random.default_rng(3)
    for gains in (PSFGains(), PSFGains.paper_experiment()):
        c = PSFController(gains)
        for _ in range(50):
            th, dth, thd, dthd = (rng.normal(size=2) for _ in range(4))
            tau = c.compute(th, dth, thd, dthd, rng.normal(size=2))
            K1 = np.array([gains.K1_1, gains.K1_2]); K2 = np.array([gains.K2_1, gains.K2_2])
            np.testing.assert_allclose(tau, -K1 * (th - thd) - K2 * (dth - dthd), rtol=1e-14, atol=1e-14)
            c.advance(1e-3)
        assert c.get_state() == {}


def test_gain_sets_and_validation():
    d = FixedTimeGains()
    assert (d.K11_1, d.K11_2, d.k_b_1, d.k_b_2, d.Gamma_1, d.xi_tau_2) == (40, 30, 0.6, 0.4, 100, 2)
    e = FixedTimeGains.paper_experiment()
    assert (e.K11_1, e.K11_2, e.Gamma_1, e.Gamma_2, e.sigma_tau_2, e.k_b_1, e.mu_1) == (20, 60, 5, 10, 0.001, 0.5, 1)
    assert PSFGains.paper_experiment().K1_2 == 160
    with pytest.raises(GainError, match=r"K11_2 = -3: must be > 0"):
        FixedTimeGains(K11_2=-3)
    with pytest.raises(GainError, match="sigma_tau_1"):
        FixedTimeGains(sigma_tau_1=float("inf"))
    with pytest.raises(GainError, match="k_b_1"):
        FixedTimeGains(k_b_1=0.0)
    with pytest.raises(GainError, match="barrier_guard"):
        FixedTimeGains(barrier_guard=2)
    with pytest.raises(GainError, match="K2_1"):
        PSFGains(K2_1=float("nan"))
    with pytest.raises(GainError, match="K33_1"):
        FixedTimeGains.from_dict({"K11_1": 5.0, "K33_1": 1.0})
    g = FixedTimeGains.from_dict({"K11_1": 5.0, "barrier_guard": 1})
    assert g.K11_1 == 5.0 and g.barrier_guard == 1 and g.K11_2 == 30.0
    assert FixedTimeGains.from_dict(g.as_dict()) == g
    with pytest.raises(GainError, match="mu_2"):
        FixedTimeGains.from_dict({"mu_2": -0.1})
