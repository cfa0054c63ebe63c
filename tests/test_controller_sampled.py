"""The sampled-data fixed-time law (ftlm_controller.sampled): implicit f2 terms, computation delay."""
import math

import numpy as np
import pytest

from ftlm_analysis.closed_loop import simulate
from ftlm_controller import (ComputationDelay, FixedTimeController, FixedTimeGains, GainError,
                             ReferenceGenerator, SampledData)
from ftlm_controller.sampled import EXPLICIT, IMPLICIT, solve_implicit_f2
from ftlm_controller.variants import make_fixed_time
from ftlm_plant import Plant, PlantParameters

# a state with the torque well outside the deadzone on both joints
STATE = ((0.05, -0.03), (0.4, -0.6), (0.0, 0.0), (0.2, 0.1), (0.5, -0.3))


def test_nominal_model_defaults_are_the_plants_hub_data():
    sd, p = SampledData(), PlantParameters()
    assert sd.nominal_inertia_1 == pytest.approx(p.J_hub1, rel=1e-3)
    assert sd.nominal_inertia_2 == pytest.approx(p.J_hub2, rel=1e-3)
    assert (sd.nominal_damping_1, sd.nominal_damping_2) == (p.B1, p.B2)
    assert (sd.nominal_deadzone_right_1, sd.nominal_deadzone_left_2) == (p.b_r1, p.b_l2)
    assert (sd.discretisation_1, sd.discretisation_2, sd.computation_delay) == (IMPLICIT, IMPLICIT, 1)
    assert SampledData.as_written().explicit_only and not SampledData.as_written().computation_delay


@pytest.mark.parametrize("name, value", [("nominal_inertia_2", 0.0), ("nominal_damping_1", -1.0),
                                         ("nominal_deadzone_left_1", 0.5), ("discretisation_1", 2),
                                         ("computation_delay", True), ("nominal_deadzone_slope_2", math.nan)])
def test_bad_sampled_data_names_the_parameter(name, value):
    with pytest.raises(GainError, match=name):
        SampledData(**{name: value})
    with pytest.raises(GainError, match="bogus"):
        SampledData.from_dict({"bogus": 1})


def test_explicit_sampling_is_the_law_as_written_bit_for_bit():
    a = simulate(FixedTimeController(), Plant(), ReferenceGenerator(), 0.3, 1e-3)
    b = simulate(make_fixed_time(FixedTimeGains(), sampling=SampledData.as_written()), Plant(),
                 ReferenceGenerator(), 0.3, 1e-3)
    assert np.array_equal(a["tau1"], b["tau1"]) and np.array_equal(a["tau2"], b["tau2"])


def test_implicit_at_zero_period_is_the_explicit_law():
    explicit = FixedTimeController().compute(*STATE)
    implicit = FixedTimeController(sampling=SampledData(computation_delay=0))
    assert np.array_equal(implicit.compute(*STATE), explicit)    # h = 0 before the first step


def test_implicit_tends_to_explicit_first_order_in_h():
    explicit = FixedTimeController().compute(*STATE)
    law = FixedTimeController(sampling=SampledData(computation_delay=0))
    diffs = []
    for h in (2.5e-4, 1.25e-4, 6.25e-5):
        law.set_sample_period(h)
        diffs.append(np.abs(law.compute(*STATE) - explicit))
    diffs = np.array(diffs)
    assert np.all(diffs > 0)
    ratios = diffs[:-1] / diffs[1:]
    assert np.all((ratios > 1.6) & (ratios < 2.4)), ratios      # first order: halving h about halves it


def test_implicit_torque_makes_the_predicted_f2_consistent():
    """x = alpha + gamma DZ(T(x)) holds at the returned root, on every branch."""
    rng = np.random.default_rng(3)
    K21, v2, K22, G = 1.0, 10.0, 0.01, 4.125
    sv2 = math.sqrt(v2)
    c21, band21, c22 = K21 / math.sqrt(2), K21 / sv2 / math.sqrt(2), K22 / 4

    def T(x, N):
        s = c21 * math.copysign(1.0, x) if x * x >= v2 else K21 * (x / sv2) / math.sqrt(2)
        return N - G * x - s - c22 * x ** 3

    def DZ(t):
        return t - 1.0 if t > 1.0 else (t + 1.0 if t < -1.0 else 0.0)

    branches = set()
    for _ in range(3000):
        alpha = rng.normal(0, 5)
        gamma = 10 ** rng.uniform(-3, 1)
        N = rng.normal(0, 10)
        x = solve_implicit_f2(alpha, gamma, N, G, c21, band21, sv2, c22, 1.0, -1.0, 1.0, lambda y: T(y, N))
        assert x == pytest.approx(alpha + gamma * DZ(T(x, N)), abs=1e-9 * (1 + abs(x)))
        branches.add((abs(T(x, N)) > 1.0, x * x >= v2))
    assert branches == {(False, False), (False, True), (True, False), (True, True)}


def test_delay_output_does_not_depend_on_the_inputs_of_the_same_instant():
    c = make_fixed_time(FixedTimeGains(), sampling=SampledData())
    assert isinstance(c, ComputationDelay)
    assert tuple(c.compute(*STATE)) == (0.0, 0.0)            # before the first step: parameters only
    c.advance(1e-3)
    first = tuple(c.compute(*STATE))
    assert first != (0.0, 0.0)
    assert tuple(c.compute((0.3, 0.1), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))) == first


def test_delay_state_round_trip_is_bit_exact():
    c = make_fixed_time(FixedTimeGains(), sampling=SampledData())
    for _ in range(5):
        c.compute(*STATE)
        c.advance(1e-3)
    snap = c.get_state()
    c.compute(*STATE)
    c.advance(1e-3)
    after = tuple(c.compute(*STATE))
    c.set_state(snap)
    c.compute(*STATE)
    c.advance(1e-3)
    assert tuple(c.compute(*STATE)) == after


@pytest.mark.parametrize("h", [1e-3, 2e-3, 4e-3])
@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_default_sampling_completes_20_s_where_the_law_as_written_fails(h, coupling):
    ctrl = make_fixed_time(FixedTimeGains(), sampling=SampledData())
    r = simulate(ctrl, Plant(), ReferenceGenerator(), 20.0, h, coupling=coupling)
    assert ctrl.barrier_status == 0
    assert np.degrees(np.max(np.abs(r["theta2"] - r["theta2_ref"]))) < 5.0


@pytest.mark.parametrize("scale", [0.7, 1.3])
@pytest.mark.parametrize("h", [1e-3, 2e-3])
@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_nominal_model_off_by_30_percent_still_completes(scale, h, coupling):
    d = SampledData()
    sd = SampledData.from_dict({n: scale * getattr(d, n) for n in
                                ("nominal_inertia_1", "nominal_inertia_2", "nominal_damping_1",
                                 "nominal_damping_2")})
    ctrl = make_fixed_time(FixedTimeGains(), sampling=sd)
    simulate(ctrl, Plant(), ReferenceGenerator(), 20.0, h, coupling=coupling)
    assert ctrl.barrier_status == 0
