"""The fixed-time law on a double-integrator pair m_i q_i'' = N(tau_i) with a +-1 deadzone."""
import numpy as np
import pytest

from ftlm_controller import FixedTimeController, FixedTimeGains, PSFController, ReferenceGenerator


def deadzone(u, br=1.0, bl=-1.0):
    return np.where(u >= br, u - br, np.where(u <= bl, u - bl, 0.0))


def simulate(ctrl, masses, T=9.5, dt=1e-3):
    ref = ReferenceGenerator()
    m = np.asarray(masses)
    q = np.zeros(2); v = np.zeros(2)
    n = int(round(T / dt))
    err = np.empty((n, 2)); f1max = np.zeros(2); wmax = 0.0
    for k in range(n):
        p, pv, pa = ref.evaluate(k * dt)
        tau = ctrl.compute(q, v, p, pv, pa)
        f1max = np.maximum(f1max, np.abs(np.asarray(ctrl.f1)))
        if hasattr(ctrl, "weight_norm"):
            wmax = max(wmax, float(np.max(ctrl.weight_norm)), float(np.max(ctrl.weight_tau_norm)))
        ctrl.advance(dt)
        a = deadzone(tau) / m                       # torque held over the step: exact update
        q = q + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
        err[k] = q - ref.evaluate((k + 1) * dt)[0]
    return err, f1max, wmax


@pytest.mark.parametrize("masses", [(0.23, 0.0094), (1.0, 0.3)])
def test_fixed_time_law_tracks_double_integrators_with_deadzone(masses):
    g = FixedTimeGains()
    ctrl = FixedTimeController(g)
    err, f1max, wmax = simulate(ctrl, masses)
    assert np.all(f1max < [g.k_b_1, g.k_b_2])               # inside the barrier throughout
    assert ctrl.barrier_status == 0
    final = np.max(np.abs(err[-1000:]), axis=0)              # t = 8.5-9.5 s: low level, 3.5 s after the fall
    assert np.all(final < np.radians(0.5)), np.degrees(final)
    peak = np.max(np.abs(err), axis=0)
    assert np.all(peak < np.radians(6.0)), np.degrees(peak)
    assert 0.0 < wmax < 10.0                                 # weights adapt and stay bounded


def test_zero_weights_would_not_compensate_deadzone_as_well():
    """Sanity check that the test above can fail: PSF with small gains leaves a large error."""
    err, _, _ = simulate(PSFController(__import__("ftlm_controller").PSFGains(K1_1=2, K1_2=2, K2_1=1, K2_2=1)),
                         (0.23, 0.0094), T=4.0)
    assert np.max(np.abs(err[-500:])) > np.radians(0.5)
