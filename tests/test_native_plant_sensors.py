"""FTLMPlantNative with the rig's sensor models and Coulomb friction (issue 13 item 2): the
pythonfmu FTLMPlant's interface, its floats bit for bit for every shipped parameter set (open
loop on a closed loop's torques, and closed loop through the master), FMU state, and fmi2Error
with a log line on bad sensor parameters."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from fmu_tools import OpenedFMU, assert_parameter_refused
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm_plant import PlantParameters
from test_interop_support import product  # noqa: F401

DT = 1e-3


def _plant_values(set_name: str) -> dict:
    """The set's plant.* values as FMU start values."""
    return {k.split(".", 1)[1]: v for k, v in PARAMETER_SETS[set_name].items() if k.startswith("plant.")}


def _outputs(fmu):
    return [v.name for v in fmu.description.modelVariables if v.causality == "output"]


def _replay(path, start_values, torques, steps=None):
    """Open loop: the torque sequence at communication steps `steps` (default DT each);
    every output at t0 and after each step."""
    fmu = OpenedFMU(str(path))
    try:
        fmu.initialize(start_values)
        names = _outputs(fmu)
        refs = [fmu.vr[n] for n in names]
        tau = [fmu.vr["tau1"], fmu.vr["tau2"]]
        rows = [fmu.slave.getReal(refs)]
        t = 0.0
        for k, (tau1, tau2) in enumerate(torques):
            h = DT if steps is None else float(steps[k])
            fmu.slave.setReal(tau, [tau1, tau2])
            fmu.slave.doStep(t, h)
            t += h
            rows.append(fmu.slave.getReal(refs))
        return names, np.array(rows)
    finally:
        fmu.close()


def _bits(a):
    # compares the sign of zero and NaN payloads too, unlike ==
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def test_same_interface_as_the_python_plant(product):
    """The Python plant's variables, then the four accelerations of Model Exchange; the same
    dependencies on inputs but tau_applied's: the native plant declares it depends on its tau
    (true in Model Exchange, conservative in co-simulation: one ModelStructure serves both)."""
    python = read_model_description(str(product["FTLMPlant"]))
    native = read_model_description(str(product["FTLMPlantNative"]))
    assert native.coSimulation.canGetAndSetFMUstate and native.coSimulation.canHandleVariableCommunicationStepSize
    assert len(python.modelVariables) == 2 + 20 + len(PlantParameters.__dataclass_fields__)
    assert [v.name for v in native.modelVariables[len(python.modelVariables):]] == [
        "ddtheta1", "ddalpha1", "ddtheta2", "ddalpha2"]
    assert all(v.causality == "local" for v in native.modelVariables[len(python.modelVariables):])
    defaults = PlantParameters().as_dict()
    for p, n in zip(python.modelVariables, native.modelVariables):
        same = ("name", "valueReference", "causality", "variability", "type", "unit")
        assert [getattr(n, a) for a in same] == [getattr(p, a) for a in same], p.name
        if p.name not in ("tau1_applied", "tau2_applied"):
            assert n.description == p.description, p.name
        if p.causality == "parameter":
            default = defaults[p.name]
            if p.type == "Real":
                assert float(n.start) == float(p.start) == default, p.name   # exact in both
            elif p.type == "Integer":
                assert int(n.start) == int(p.start) == default, p.name
            else:
                assert n.start == p.start == ("true" if default else "false"), p.name

    def dependencies(unknowns):
        return [(u.variable.name,
                 sorted(v.name for v in (u.dependencies or []) if v.causality in ("input", "parameter")))
                for u in unknowns]

    feedthrough = {"tau1_applied": ["tau1"], "tau2_applied": ["tau2"]}
    assert dependencies(native.outputs) == [(name, feedthrough.get(name, []))
                                            for name, _ in dependencies(python.outputs)]
    assert all(deps == [] for _, deps in dependencies(python.outputs))   # no direct feedthrough
    # at initialization: every parameter, and tau_applied its tau; the accelerations the torques
    python_initial = dict(dependencies(python.initialUnknowns))
    native_initial = dict(dependencies(native.initialUnknowns))
    for name, deps in python_initial.items():
        assert native_initial[name] == sorted(deps + feedthrough.get(name, [])), name
    assert set(native_initial) - set(python_initial) == {"ddtheta1", "ddalpha1", "ddtheta2", "ddalpha2"}


@pytest.fixture(scope="module")
def closed_loop_torques():
    """set name -> (torques (n, 2), step sizes (n,), true angles (n + 1, 4)) of a 20 s in-process
    closed loop with the set's fixed-time controller on the Python plant
    (ftlm_analysis.closed_loop; its steps t_k+1 - t_k jitter in the last bits, as a master's)."""
    from ftlm.studies.rig_study import make_controllers, make_plant
    from ftlm_analysis.closed_loop import simulate
    from ftlm_controller import ReferenceGenerator

    cache = {}

    def get(set_name):
        if set_name not in cache:
            values = dict(PARAMETER_SETS[set_name])
            fixed_time, _, _ = make_controllers(values)
            out = simulate(fixed_time, make_plant(values), ReferenceGenerator(), 20.0, DT)
            torques = np.c_[out["tau1"], out["tau2"]][:-1]
            angles = np.c_[out["theta1"], out["theta2"], out["alpha1"], out["alpha2"]]
            cache[set_name] = torques, np.diff(out["time"]), angles
        return cache[set_name]

    return get


@pytest.mark.parametrize("set_name", list(PARAMETER_SETS))
def test_bit_identical_to_the_python_plant_over_20_s_for_every_set(product, closed_loop_torques, set_name):
    torques, steps, angles = closed_loop_torques(set_name)
    values = _plant_values(set_name)
    names, python = _replay(product["FTLMPlant"], values, torques, steps)
    native_names, native = _replay(product["FTLMPlantNative"], values, torques, steps)
    assert native_names == names and python.shape == (20001, 20)
    # the replay retraces the closed loop (the same Python plant, the same torques)
    true = [names.index(n) for n in ("theta1_true", "theta2_true", "alpha1_true", "alpha2_true")]
    assert np.array_equal(python[:, true], angles)
    assert np.all(np.isfinite(native)) and np.abs(native[:, names.index("theta1_true")]).max() > 0.1
    assert np.array_equal(_bits(native), _bits(python))
    measured = [names.index(n) for n in ("theta1", "theta2", "alpha1", "alpha2")]
    if "rig" in set_name:   # the sensor models are on: what the controller sees is not the truth
        assert not np.array_equal(python[:, measured], python[:, true])
    else:
        assert np.array_equal(_bits(python[:, measured]), _bits(python[:, true]))


SENSOR_EDGE_CASES = {
    # zeta = 1 and zeta > 1: the other two branches of the closed-form discretisation;
    # small negative hub angles: a -0.0 count must be reported as +0.0, as Python's round() does
    "critical_filters_negative_start": {
        **_plant_values("virtual-rig"), "velocity_filter_damping": 1.0, "theta1_0": -3e-6, "theta2_0": -1e-7,
        "noise_seed": 12345678901234567.0},
    "overdamped_filters_friction_substeps": {
        **_plant_values("virtual-rig"), "velocity_filter_damping": 2.5, "coulomb_friction1": 0.1,
        "coulomb_friction2": 0.01, "substeps": 3, "deflection_noise_std1": 0.0},
    "encoder_only": {"encoder_lines": 500.0, "gear_ratio2": 70.0, "theta2_0": -2e-5},
    "filters_only_underdamped": {"encoder_velocity_cutoff": 150.0, "deflection_velocity_cutoff": 9.0,
                                 "velocity_filter_damping": 0.3},
}


@pytest.mark.parametrize("case", SENSOR_EDGE_CASES)
def test_bit_identical_with_variable_steps_and_every_filter_branch(product, case):
    rng = np.random.default_rng(17)
    n = 3000
    t = np.arange(n) * DT
    torques = np.c_[3.0 * np.sin(3 * t) + rng.normal(0, 0.3, n), -1.1 * np.cos(5 * t)]
    # a master's dt jitters in the last bits (kept coefficients) and changes for real (new ones)
    steps = DT * (1.0 + 1e-13 * rng.standard_normal(n))
    steps[1000:1100] = 4e-4
    steps[2000:2010] = 2.5e-3
    values = SENSOR_EDGE_CASES[case]
    names, python = _replay(product["FTLMPlant"], values, torques, steps)
    _, native = _replay(product["FTLMPlantNative"], values, torques, steps)
    assert np.array_equal(_bits(native), _bits(python))
    if "theta2_0" in values:
        assert _bits(python[:1, names.index("theta2")]).tolist() == [0]   # +0.0, not -0.0


def test_fmu_state_round_trip_with_the_rig_sensors(product):
    values = {**_plant_values("tuned-virtual-rig"), "coulomb_friction1": 0.1}
    rng = np.random.default_rng(5)
    torques = 3.0 * rng.standard_normal((1600, 2))
    results = {}
    for model in ("FTLMPlant", "FTLMPlantNative"):
        fmu = OpenedFMU(str(product[model]))
        try:
            fmu.initialize(values)
            refs = [fmu.vr[n] for n in _outputs(fmu)]
            tau = [fmu.vr["tau1"], fmu.vr["tau2"]]

            def run(rows, t0=0.0):
                out = []
                for k, pair in enumerate(rows):
                    fmu.slave.setReal(tau, list(pair))
                    fmu.slave.doStep(t0 + k * DT, DT)
                    out.append(fmu.slave.getReal(refs))
                return out

            run(torques[:1000])
            state = fmu.slave.getFMUstate()
            at_state = fmu.slave.getReal(refs)
            # a real change of step size re-discretises the filters; the state brings the old ones back
            fmu.slave.doStep(1.0, 4e-4)
            first = run(torques[1000:], 1.0 + 4e-4)   # doStep continues the instance's time (issue 16)
            fmu.slave.setFMUstate(state)
            assert fmu.slave.getReal(refs) == at_state
            second = run(torques[1000:], 1.0)
            fmu.slave.freeFMUstate(state)
        finally:
            fmu.close()
        assert first != second   # the extra 0.4 ms step made a difference ...
        fmu = OpenedFMU(str(product[model]))
        try:   # ... and after the restore the run is that of an instance that never took it
            fmu.initialize(values)
            refs = [fmu.vr[n] for n in _outputs(fmu)]
            tau = [fmu.vr["tau1"], fmu.vr["tau2"]]
            straight = run(torques)[1000:]
        finally:
            fmu.close()
        assert _bits(np.array(second)).tolist() == _bits(np.array(straight)).tolist()
        results[model] = second
    assert np.array_equal(_bits(np.array(results["FTLMPlantNative"])), _bits(np.array(results["FTLMPlant"])))


@pytest.mark.parametrize("name, value, rule", [
    ("gear_ratio1", 0.0, "gear_ratio1 = 0: must be > 0"),
    ("velocity_filter_damping", -0.9, "velocity_filter_damping = -0.9: must be > 0"),
    ("coulomb_smoothing_velocity", 0.0, "coulomb_smoothing_velocity = 0: must be > 0"),
    ("encoder_lines", -1024.0, "encoder_lines = -1024: must be >= 0"),
    ("deflection_noise_std2", -1e-3, "deflection_noise_std2 = -0.001: must be >= 0"),
    ("deflection_velocity_cutoff", -1.0, "deflection_velocity_cutoff = -1: must be >= 0"),
    ("coulomb_friction2", -0.01, "coulomb_friction2 = -0.01: must be >= 0"),
    ("noise_seed", 1.5, "noise_seed = 1.5: must be an integer value in [0, 2^63)"),
    ("noise_seed", -1.0, "noise_seed = -1: must be an integer value in [0, 2^63)"),
    ("noise_seed", 2.0 ** 63, "noise_seed = 9.223372036854776e+18: must be an integer value in [0, 2^63)"),
    ("encoder_velocity_cutoff", math.inf, "encoder_velocity_cutoff = inf is not finite"),
    ("gear_ratio2", math.nan, "gear_ratio2 = nan is not finite"),
])
def test_bad_sensor_parameters_give_fmi2error_with_a_log_line(product, name, value, rule):
    assert_parameter_refused(product["FTLMPlantNative"], name, value,
                             f"fmi2ExitInitializationMode: invalid parameter: {rule}", step_size=DT)
    # the Python plant refuses the same value with the same rule (it prints the value as repr)
    python = OpenedFMU(str(product["FTLMPlant"]))
    try:
        python.initialize({name: value})
        assert f"invalid parameter: {name} = " in python.log_text()
        assert rule.split(": ", 1)[-1] in python.log_text()
    finally:
        python.close()


def test_closed_loop_through_the_master_equals_the_python_plant(product, tmp_path, capsys):
    """ftlm run FTLM.ssp --parameters tuned-virtual-rig, once as built and once with
    --replace plant=FTLMPlantNative.fmu: the same CSV, every column, bit for bit."""
    from ftlm.cli import main

    ours, swapped = tmp_path / "python.csv", tmp_path / "native.csv"
    common = ["--parameters", "tuned-virtual-rig", "--stop-time", "20", "--quiet"]
    assert main(["run", str(product["FTLM"]), *common, "--output", str(ours)]) == 0
    code = main(["run", str(product["FTLM"]), "--replace", f"plant={product['FTLMPlantNative']}", *common,
                 "--output", str(swapped)])
    out = capsys.readouterr()
    assert code == 0 and out.err == ""   # nothing dropped: the native plant has every parameter
    a, b = read_csv(str(ours)), read_csv(str(swapped))
    assert a.dtype.names == b.dtype.names and len(a) == len(b) == 20001
    assert "plant.theta1_true" in a.dtype.names and not np.array_equal(a["plant.theta1"], a["plant.theta1_true"])
    for name in a.dtype.names:
        assert np.array_equal(_bits(a[name]), _bits(b[name])), name
