"""Settling-time bounds (eqs. 8, 54/67, 64-65)."""
import math

import pytest

from ftlm_controller import FixedTimeGains, fixed_time_settling_bound, lemma5_settling_time
from ftlm_controller.settling import kappa_margin


def test_eq8():
    assert lemma5_settling_time(2.0, 4.0, 3.0, 0.5) == pytest.approx(1 / (2 * 2) + 1 / (4 * 0.5))
    with pytest.raises(ValueError):
        lemma5_settling_time(1.0, 1.0, 0.9, 0.5)


def test_eq67_is_eq8_applied_to_eq66_and_parts():
    g = FixedTimeGains()
    lam_J = 0.25
    b = fixed_time_settling_bound(g, lam_J, Lambda=0.3)
    assert b.T_max == pytest.approx(lemma5_settling_time((1 - 0.3) * b.phi2 / 3, b.phi1, 2.0, 0.5))
    assert b.phi1 == pytest.approx(min(30.0, 0.1 / math.sqrt(lam_J),
                                       math.sqrt(2) * 0.5 * 10, math.sqrt(2) * 0.8 * 10))
    assert b.phi2 == pytest.approx(min(10 / 2, 0.001 / (2 * lam_J ** 2),
                                       4 * kappa_margin(0.25, 1.5) * 100 ** 2 / 2))
    assert b.T_max == pytest.approx(2 / b.phi1 + 3 / (0.7 * b.phi2))
    # paper-literal reading (n_joints = 1) gives a smaller bound
    assert fixed_time_settling_bound(g, lam_J, 0.3, n_joints=1).T_max < b.T_max
    with pytest.raises(ValueError, match="eq. 53"):
        fixed_time_settling_bound(g, lam_J, 0.3, kappa1=1.0)
    with pytest.raises(ValueError, match="Lambda"):
        fixed_time_settling_bound(g, lam_J, 1.0)
