"""ftlm_controller.variants: variant 1 with beta = gamma = 0 is the law as written; composition only."""
import numpy as np
import pytest

from ftlm_analysis.closed_loop import simulate
from ftlm_controller import FixedTimeController, FixedTimeGains, ReferenceGenerator
from ftlm_controller.variants import COMPOSITE, CompositeOutputController, make_fixed_time
from ftlm_plant import Plant


def test_zero_weights_reproduce_the_law_as_written_bit_for_bit():
    a = simulate(FixedTimeController(), Plant(), ReferenceGenerator(), 0.3, 1e-3)
    b = simulate(make_fixed_time(FixedTimeGains(), COMPOSITE), Plant(), ReferenceGenerator(), 0.3, 1e-3)
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_composite_feeds_theta_plus_beta_alpha():
    ctrl = CompositeOutputController(FixedTimeGains(), beta=(-1.0, 0.5), gamma=(2.0, 0.0))
    law = FixedTimeController()
    args = ((0.01, 0.02), (0.1, -0.1), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    tau = ctrl.compute(*args, alpha=(0.02, -0.01), dalpha=(0.3, 0.2))
    expected = law.compute((0.01 - 0.02, 0.02 - 0.005), (0.1 + 0.3, -0.1 + 0.1), *args[2:])
    assert np.array_equal(tau, expected)
    assert ctrl.f1 == law.f1                      # diagnostics are the law's


def test_unknown_variant_is_refused():
    with pytest.raises(ValueError, match="variant"):
        make_fixed_time(FixedTimeGains(), 7)
