"""The controller and reference FMUs: validation, interface, same floats as the packages, state."""
import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmu_tools import OpenedFMU
from ftlm_controller import FixedTimeController, PSFController
from ftlm_controller.gains import FixedTimeGains, PSFGains
from ftlm_controller.reference import ReferenceGenerator, ReferenceParams
from ftlm_controller.sampled import SampledData
from ftlm_controller.variants import make_fixed_time, make_psf

DT = 1e-3
# the law as written at the sample (explicit, no computation delay): what these tests compare with
# FixedTimeController(); the FMU's defaults (implicit, delayed) are tests/test_fmu_sampled.py's
AS_WRITTEN = SampledData.as_written().as_dict()
MEASUREMENTS = ["theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2"]
REFERENCES = ["theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref"]
FT_DIAGNOSTICS = [f"{name}_{j}" for name in ("f1", "f2", "lambda1", "dlambda1", "barrier", "nn_dynamics",
                                             "nn_deadzone", "weight_norm", "weight_tau_norm") for j in (1, 2)]


def _inputs(n, seed=11):
    """Plausible measurement/reference sequences inside the barrier region."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    theta_ref = np.vstack([0.2 * np.sin(2 * t), 0.1 * np.sin(3 * t)])
    theta = theta_ref + 0.05 * rng.standard_normal((2, n))
    rows = np.vstack([
        theta, 0.5 * rng.standard_normal((2, n)), 0.01 * rng.standard_normal((4, n)),
        theta_ref, np.vstack([0.4 * np.cos(2 * t), 0.3 * np.cos(3 * t)]),
        np.vstack([-0.8 * np.sin(2 * t), -0.9 * np.sin(3 * t)]),
    ])
    return rows.T  # (n, 14) in MEASUREMENTS + REFERENCES order


def _run_fmu(fmu, inputs, outputs, step=DT, start=0):
    """Steps from communication point ``start`` * step on (doStep must continue the FMU's time)."""
    refs_in = [fmu.vr[n] for n in MEASUREMENTS + REFERENCES]
    refs_out = [fmu.vr[n] for n in outputs]
    rows = []
    for k, row in enumerate(inputs):
        fmu.slave.setReal(refs_in, list(row))
        rows.append(fmu.slave.getReal(refs_out))
        fmu.slave.doStep((start + k) * step, step)
    return np.array(rows)


def _run_law(law, inputs, step=DT):
    rows = []
    for row in inputs:
        theta, dtheta = row[0:2], row[2:4]
        tau = law.compute(theta, dtheta, row[8:10], row[10:12], row[12:14])
        rows.append(list(tau))
        law.advance(step)
    return np.array(rows)


@pytest.mark.parametrize("model", ["FixedTimeController", "PSFController", "Reference"])
def test_validates_with_no_problems(built_fmu, model):
    assert validate_fmu(str(built_fmu(model))) == []


@pytest.mark.parametrize("model", ["FixedTimeController", "PSFController"])
def test_controllers_share_the_slot_interface(built_fmu, model):
    md = read_model_description(built_fmu(model))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == MEASUREMENTS + REFERENCES
    outputs = {o.variable.name: o for o in md.outputs}
    assert {"tau1", "tau2"} <= set(outputs)
    # Direct feedthrough: the torque depends on the inputs at the same instant.
    assert {v.name for v in outputs["tau1"].dependencies} == set(MEASUREMENTS + REFERENCES)
    assert all(v.unit for v in md.modelVariables if v.type == "Real")


def test_reference_outputs_exactly_the_reference_names(built_fmu):
    md = read_model_description(built_fmu("Reference"))
    assert [o.variable.name for o in md.outputs] == REFERENCES
    assert not [v for v in md.modelVariables if v.causality == "input"]


def test_fixed_time_defaults_are_the_section_4_1_gains(built_fmu):
    md = read_model_description(built_fmu("FixedTimeController"))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    for name, value in FixedTimeGains().as_dict().items():
        assert float(starts[name]) == value, name
    assert float(starts["K11_1"]) == 40.0 and float(starts["k_b_2"]) == 0.4


@pytest.mark.parametrize("model, law, outputs", [
    ("FixedTimeController", lambda: FixedTimeController(FixedTimeGains()), ["tau1", "tau2"]),
    ("PSFController", lambda: PSFController(PSFGains()), ["tau1", "tau2"]),
])
def test_same_floats_as_the_package(built_fmu, model, law, outputs):
    inputs = _inputs(400)
    fmu = OpenedFMU(built_fmu(model))
    try:
        fmu.initialize(AS_WRITTEN if model == "FixedTimeController" else None)
        through_fmi = _run_fmu(fmu, inputs, outputs)
    finally:
        fmu.close()
    assert np.array_equal(through_fmi, _run_law(law(), inputs))


def _run_law_with_deflections(law, inputs, step=DT):
    rows = []
    for row in inputs:
        tau = law.compute(row[0:2], row[2:4], row[8:10], row[10:12], row[12:14], row[4:6], row[6:8])
        rows.append(list(tau))
        law.advance(step)
    return np.array(rows)


@pytest.mark.parametrize("model, make", [
    ("FixedTimeController", lambda v, b, g: make_fixed_time(FixedTimeGains(), v, b, g)),
    ("PSFController", lambda v, b, g: make_psf(PSFGains(), v, b, g)),
])
def test_composite_output_variant_reaches_the_law(built_fmu, model, make):
    """variant = 1 with beta, gamma: both controller FMUs give their package's composite law,
    which uses the deflection inputs; variant 0 (default) ignores them."""
    inputs = _inputs(300, seed=5)
    inputs[:, 4:8] = 0.05 * np.sin(np.arange(len(inputs)) * DT * 30.0)[:, None]
    beta, gamma = (-1.4972, -0.3211), (2.2276, 0.1919)
    fmu = OpenedFMU(built_fmu(model))
    try:
        fmu.initialize({"variant": 1, "beta_1": beta[0], "beta_2": beta[1],
                        "gamma_1": gamma[0], "gamma_2": gamma[1],
                        **(AS_WRITTEN if model == "FixedTimeController" else {})})
        through_fmi = _run_fmu(fmu, inputs, ["tau1", "tau2"])
    finally:
        fmu.close()
    assert np.array_equal(through_fmi, _run_law_with_deflections(make(1, beta, gamma), inputs))
    assert not np.array_equal(through_fmi, _run_law(make(0, beta, gamma), inputs))


def test_sample_time_is_the_communication_step(built_fmu):
    """The adaptation integrates over the step the master takes: at 4 ms the
    FMU equals the law advanced by 4 ms, and differs from the 1 ms law."""
    inputs = _inputs(300, seed=8)
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize(AS_WRITTEN)
        through_fmi = _run_fmu(fmu, inputs, ["tau1", "tau2"], step=4e-3)
    finally:
        fmu.close()
    assert np.array_equal(through_fmi, _run_law(FixedTimeController(), inputs, step=4e-3))
    assert not np.array_equal(through_fmi, _run_law(FixedTimeController(), inputs, step=1e-3))


def test_outputs_follow_the_inputs_of_the_communication_point(built_fmu):
    """Direct feedthrough: new inputs change the torque before any step; without
    new inputs, reading again gives the same value."""
    inputs = _inputs(2)
    refs_in = [n for n in MEASUREMENTS + REFERENCES]
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize(AS_WRITTEN)
        first = _run_fmu(fmu, inputs[:1], ["tau1", "tau2"])[-1]
        for name, value in zip(refs_in, inputs[1]):
            fmu.set(name, value)
        now = fmu.get("tau1", "tau2")
        assert now != list(first)
        assert fmu.get("tau1", "tau2") == now
    finally:
        fmu.close()


def test_section_5_2_gains_reach_the_law(built_fmu):
    """The experiment set set through parameters gives the package's experiment law."""
    gains = FixedTimeGains.paper_experiment()
    inputs = _inputs(200, seed=2)
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize({**gains.as_dict(), **AS_WRITTEN})
        through_fmi = _run_fmu(fmu, inputs, ["tau1", "tau2"])
    finally:
        fmu.close()
    assert np.array_equal(through_fmi, _run_law(FixedTimeController(gains), inputs))


def test_reference_same_floats_as_the_generator(built_fmu):
    fmu = OpenedFMU(built_fmu("Reference"))
    generator = ReferenceGenerator(ReferenceParams(phase_2=0.3))
    try:
        fmu.initialize({"phase_2": 0.3})
        refs = [fmu.vr[n] for n in REFERENCES]
        for k in range(1500):
            t = k * DT
            (p1, p2), (v1, v2), (a1, a2) = generator.evaluate_scalars(t)
            assert fmu.slave.getReal(refs) == [p1, p2, v1, v2, a1, a2], t
            # As the master steps: t_k = k h and a step of t_k+1 - t_k, so
            # the FMU's t_k + step lands exactly on t_k+1.
            fmu.slave.doStep(t, (k + 1) * DT - t)
    finally:
        fmu.close()


def test_fixed_time_state_round_trip_includes_the_weights(built_fmu):
    inputs = _inputs(600, seed=4)
    outputs = ["tau1", "tau2", "weight_norm_1", "weight_tau_norm_2"]
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize(AS_WRITTEN)
        _run_fmu(fmu, inputs[:200], outputs)
        state = fmu.slave.getFMUstate()
        first = _run_fmu(fmu, inputs[200:], outputs, start=200)
        fmu.slave.setFMUstate(state)   # back to t = 200 DT
        second = _run_fmu(fmu, inputs[200:], outputs, start=200)
        fmu.slave.freeFMUstate(state)
    finally:
        fmu.close()
    assert first[-1, 2] > 0.0  # the weights did adapt, so the state mattered
    assert np.array_equal(first, second)


def test_diagnostics_are_finite_and_consistent(built_fmu):
    inputs = _inputs(50)
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize(AS_WRITTEN)
        values = _run_fmu(fmu, inputs, FT_DIAGNOSTICS + ["tau1"])
    finally:
        fmu.close()
    assert np.isfinite(values).all()
    f1_1 = values[:, FT_DIAGNOSTICS.index("f1_1")]
    assert np.allclose(f1_1, inputs[:, 0] - inputs[:, 8], rtol=0, atol=0)


def _violating(fmu, guard):
    fmu.initialize({"barrier_guard": guard, "k_b_1": 0.1, **AS_WRITTEN})
    refs_in = [fmu.vr[n] for n in MEASUREMENTS + REFERENCES]
    row = [0.3] + [0.0] * 13  # |f1_1| = 0.3 rad > k_b_1 = 0.1 rad
    fmu.slave.setReal(refs_in, row)
    return fmu.slave.getReal([fmu.vr["tau1"], fmu.vr["tau2"]]), fmu.slave.getInteger([fmu.vr["barrier_status"]])[0]


def test_barrier_guard_stop_mode_refuses_the_step(built_fmu):
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        tau, status = _violating(fmu, guard=0)
        assert status == 1 and all(map(math.isnan, tau))   # stopped: NaN, which no host can mistake
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, DT)
        errors = [text for level, text in fmu.messages if level == 3]
        # the stop, logged when it is found, then the refused step
        assert len(errors) == 2 and "joint 1" in errors[0] and "k_b_1" in errors[0] and "t = 0.0" in errors[0]
        assert "controller stopped at t = 0.0" in errors[1] and "refused" in errors[1]
    finally:
        fmu.close()


def test_barrier_guard_stop_is_latched_for_a_host_that_ignores_discard(built_fmu):
    # a host that keeps stepping after fmi2Discard: every later step is refused and logged at
    # Error, the torque stays NaN and barrier_status 1, even once the inputs are back inside
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        _violating(fmu, guard=0)
        inside = [0.05] + [0.0] * 13
        refs_in = [fmu.vr[n] for n in MEASUREMENTS + REFERENCES]
        for k in range(4):
            with pytest.raises(FMICallException):
                fmu.slave.doStep(k * DT, DT)
            fmu.slave.setReal(refs_in, inside)
            assert all(map(math.isnan, fmu.get("tau1", "tau2")))
            assert fmu.slave.getInteger([fmu.vr["barrier_status"]]) == [1]
        errors = [text for level, text in fmu.messages if level == 3]
        assert len(errors) == 5 and "joint 1" in errors[0]    # the stop, then 4 refused steps
        assert all("controller stopped at t = 0.0" in text and "refused" in text for text in errors[1:])
        # fmi2Reset starts it again
        fmu.slave.reset()
        fmu.initialize({"k_b_1": 0.1, **AS_WRITTEN})
        fmu.slave.setReal(refs_in, inside)
        assert fmu.get("tau1")[0] != 0.0 and fmu.slave.getInteger([fmu.vr["barrier_status"]]) == [0]
        fmu.slave.doStep(0.0, DT)
    finally:
        fmu.close()


def test_restoring_a_state_before_the_stop_undoes_it(built_fmu):
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize({"k_b_1": 0.1, **AS_WRITTEN})
        refs_in = [fmu.vr[n] for n in MEASUREMENTS + REFERENCES]
        fmu.slave.setReal(refs_in, [0.05] + [0.0] * 13)
        before = fmu.slave.getFMUstate()
        fmu.slave.setReal(refs_in, [0.3] + [0.0] * 13)
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, DT)
        fmu.slave.setFMUstate(before)
        fmu.slave.setReal(refs_in, [0.05] + [0.0] * 13)
        assert fmu.slave.getInteger([fmu.vr["barrier_status"]]) == [0]
        fmu.slave.doStep(0.0, DT)
        fmu.slave.freeFMUstate(before)
    finally:
        fmu.close()


def test_barrier_guard_saturate_mode_continues_with_a_warning(built_fmu):
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        tau, status = _violating(fmu, guard=1)
        assert status == 1 and all(map(math.isfinite, tau)) and tau[0] != 0.0
        fmu.slave.doStep(0.0, DT)
        warnings = [text for level, text in fmu.messages if level == 1]
        assert len(warnings) == 1 and "saturated barrier" in warnings[0]
    finally:
        fmu.close()


@pytest.mark.parametrize("model", ["FixedTimeController", "PSFController"])
def test_non_finite_input_refused_naming_it(built_fmu, model):
    fmu = OpenedFMU(built_fmu(model))
    try:
        fmu.initialize()
        fmu.set("dtheta2_ref", math.nan)
        tau = fmu.get("tau1", "tau2")
        assert all(map(math.isfinite, tau))  # no NaN handed on
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, DT)
        assert "dtheta2_ref" in fmu.log_text()
    finally:
        fmu.close()


def test_invalid_gain_fails_initialization_naming_it(built_fmu):
    fmu = OpenedFMU(built_fmu("FixedTimeController"))
    try:
        fmu.initialize({"K11_2": -3.0})
        assert any(level == 3 and "K11_2" in text for level, text in fmu.messages)
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, DT)
    finally:
        fmu.close()
