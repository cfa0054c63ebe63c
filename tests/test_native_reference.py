"""ReferenceNative (issue 13 item 1): the native C Reference FMU against the pythonfmu
Reference: interface, bit-identical outputs with and without input shaping, FMU state,
fmi2Error on bad parameters."""
from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from fmu_tools import OpenedFMU, assert_parameter_refused
from ftlm_controller.reference import DEFAULT_PLANT_MODES, EI, UNSHAPED, ZV, ZVD, ReferenceParams, shaper_parameters
from test_interop_support import product  # noqa: F401

OUTPUTS = ("theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref")

SETTINGS = {
    "defaults": {},
    "shaped_zvd_zv_common": shaper_parameters(DEFAULT_PLANT_MODES, (ZVD, ZV)),
    "shaped_per_joint_sine_step": {
        "waveform_1": 2, "period_1": 3.7, "phase_1": 0.25, "offset_1": -0.05,
        "waveform_2": 1, "phase_2": 1.5, "amplitude_2": -0.3, "transition_time_2": 0.8,
        **shaper_parameters([(5.0, 0.1), (21.0, 0.0)], (EI, ZVD), joints=(1,), ei_tolerance=0.08),
        **shaper_parameters([(12.5, 0.3)], (ZV,), joints=(2,)),
    },
    "shaped_square_ei_ei_mode2_only": {
        "period_1": 4.0, "phase_2": -1.3, "amplitude_1": 0.4, "max_velocity_2": 1.0,
        **shaper_parameters(DEFAULT_PLANT_MODES, (EI, EI), joints=(1,)),
        "mode2_shaper_2": ZV, "mode2_omega_2": 9.5, "mode2_zeta_2": 0.05,
    },
}


def _run(path, start_values, steps=20000, dt=1e-3, start_time=0.0):
    fmu = OpenedFMU(str(path))
    try:
        fmu.initialize(start_values, start_time=start_time)
        refs = [fmu.vr[n] for n in OUTPUTS]
        rows = [fmu.slave.getReal(refs)]
        for k in range(steps):
            t = start_time + k * dt
            fmu.slave.doStep(t, start_time + (k + 1) * dt - t)
            rows.append(fmu.slave.getReal(refs))
        return np.array(rows)
    finally:
        fmu.close()


def _bits(a):
    return np.ascontiguousarray(a).view(np.int64)


def test_product_has_the_native_reference(product):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(product["ReferenceNative"])) == []
    with zipfile.ZipFile(product["ReferenceNative"]) as zf:
        names = zf.namelist()
    assert "sources/ReferenceNative.c" in names and "sources/fmi2_slave.h" in names


def test_same_interface_as_the_python_reference(product):
    python = read_model_description(str(product["Reference"]))
    native = read_model_description(str(product["ReferenceNative"]))
    assert native.coSimulation.canGetAndSetFMUstate and native.coSimulation.canHandleVariableCommunicationStepSize
    assert len(native.modelVariables) == len(python.modelVariables) == 36
    defaults = ReferenceParams().as_dict()
    for p, n in zip(python.modelVariables, native.modelVariables):
        same = ("name", "valueReference", "causality", "variability", "type", "unit", "description")
        assert [getattr(n, a) for a in same] == [getattr(p, a) for a in same], p.name
        if p.causality == "parameter":
            assert float(n.start) == float(p.start) == defaults[p.name], p.name   # exact in both

    def dependencies(unknowns):
        return [(u.variable.name, sorted(v.name for v in (u.dependencies or []))) for u in unknowns]

    assert dependencies(native.outputs) == dependencies(python.outputs)
    assert all(deps == [] for _, deps in dependencies(native.outputs))   # no direct feedthrough
    assert dependencies(native.initialUnknowns) == dependencies(python.initialUnknowns)


@pytest.mark.parametrize("name", SETTINGS)
def test_bit_identical_to_the_python_reference_over_20_s(product, name):
    python = _run(product["Reference"], SETTINGS[name])
    native = _run(product["ReferenceNative"], SETTINGS[name])
    assert np.all(np.isfinite(native)) and np.abs(native[:, :2]).max() > 0.1
    assert np.array_equal(_bits(native), _bits(python))
    # every setting shapes (the defaults too: ZVD x ZV): the outputs differ from the plain reference's
    unshaped = {**{k: v for k, v in SETTINGS[name].items() if "_shaper_" not in k}, **UNSHAPED}
    assert not np.array_equal(native, _run(product["ReferenceNative"], unshaped))


def test_bit_identical_with_a_late_start_and_variable_steps(product):
    settings = SETTINGS["shaped_zvd_zv_common"]
    rng = np.random.default_rng(13)
    steps = rng.uniform(1e-4, 3e-2, 800)

    def run(path):
        fmu = OpenedFMU(str(path))
        try:
            fmu.initialize(settings, start_time=4.7)
            refs = [fmu.vr[n] for n in OUTPUTS]
            t, rows = 4.7, [fmu.slave.getReal(refs)]
            for h in steps:
                fmu.slave.doStep(t, h)
                t = t + h
                rows.append(fmu.slave.getReal(refs))
            return np.array(rows)
        finally:
            fmu.close()

    assert np.array_equal(_bits(run(product["ReferenceNative"])), _bits(run(product["Reference"])))


def test_fmu_state_round_trip(product):
    settings = SETTINGS["shaped_per_joint_sine_step"]
    fmu = OpenedFMU(str(product["ReferenceNative"]))
    try:
        fmu.initialize(settings)
        refs = [fmu.vr[n] for n in OUTPUTS]
        for k in range(1000):
            fmu.slave.doStep(k * 1e-3, 1e-3)
        state = fmu.slave.getFMUstate()
        at_state = fmu.slave.getReal(refs)
        first = []
        for k in range(1000, 1500):
            fmu.slave.doStep(k * 1e-3, 1e-3)
            first.append(fmu.slave.getReal(refs))
        fmu.slave.setFMUstate(state)
        assert fmu.slave.getReal(refs) == at_state
        second = []
        for k in range(1000, 1500):
            fmu.slave.doStep(k * 1e-3, 1e-3)
            second.append(fmu.slave.getReal(refs))
        fmu.slave.freeFMUstate(state)
    finally:
        fmu.close()
    assert first == second and first[0] != first[-1]


@pytest.mark.parametrize("name, value, message", [
    ("mode1_zeta_1", -0.02, "mode1_zeta_1 = -0.02: must be in [0, 1)"),
    ("mode2_zeta_2", 1.0, "mode2_zeta_2 = 1: must be in [0, 1)"),
    ("mode1_omega_2", 0.0, "mode1_omega_2 = 0: must be > 0"),
    ("mode2_omega_1", -3.5, "mode2_omega_1 = -3.5: must be > 0"),
    ("mode1_shaper_1", 7, "mode1_shaper_1 = 7: must be 0 (none), 1 (ZV), 2 (ZVD) or 3 (EI)"),
    ("ei_tolerance_2", 1.5, "ei_tolerance_2 = 1.5: must be in [0, 1)"),
    ("waveform_2", 3, "waveform_2 = 3: must be 0 (square), 1 (step) or 2 (sine)"),
    ("amplitude_1", math.nan, "amplitude_1 = nan: must be finite"),
    ("period_1", 0.5, "period_1 = 0.5: a square wave needs period/2 >= transition time"),
])
def test_bad_parameter_is_fmi2_error_with_a_log_line_naming_it(product, name, value, message):
    assert_parameter_refused(product["ReferenceNative"], name, value, f"invalid parameter: {message}",
                             step_size=1e-3)
