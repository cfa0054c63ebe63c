"""The FMI 3.0 builds of every FMU (build/fmus3) against the FMI 2.0 ones (build/fmus):
validation, the same interface, the same floats, the same refusals; the FMI 3.0
systems and mixed FMI 2.0 / 3.0 systems against the FMI 2.0 systems, bit for bit."""
from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmu_tools import OpenedFMU, OpenedFMU3

PYTHON_MODELS = ("FTLMPlant", "FixedTimeController", "PSFController", "Reference")
NATIVE_MODELS = ("FTLMPlantNative", "ReferenceNative", "RigidArm2", "FixedTimeControllerNative",
                 "PSFControllerNative")
DT = 1e-3
FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
DISPLAY = {"rad": "deg", "rad/s": "deg/s", "rad/s2": "deg/s2"}


@pytest.fixture(scope="module")
def fmus(built_products):
    from ftlm_native.build import c_compiler

    def pair(model):
        if model in NATIVE_MODELS and not c_compiler():
            pytest.skip("no C compiler: the native FMUs cannot be built on this machine")
        return built_products[model], built_products[f"fmi3:{model}"]

    return pair


@pytest.mark.parametrize("model", PYTHON_MODELS + NATIVE_MODELS)
def test_fmpy_validates_the_fmi3_fmu_with_no_problems(fmus, model):
    _, fmu3 = fmus(model)
    assert validate_fmu(str(fmu3)) == []
    md = read_model_description(str(fmu3))
    assert md.fmiVersion == "3.0" and md.coSimulation.canGetAndSetFMUstate
    with zipfile.ZipFile(fmu3) as zf:
        names = zf.namelist()
    assert any(n.startswith("binaries/x86_64-linux/") for n in names)
    if model in NATIVE_MODELS:   # a source FMU: FMI 3.0 lists the sources in buildDescription.xml
        assert "sources/buildDescription.xml" in names and f"sources/{model}.c" in names


@pytest.mark.parametrize("model", PYTHON_MODELS + NATIVE_MODELS)
def test_same_variables_units_defaults_and_dependencies_as_fmi2(fmus, model):
    fmu2, fmu3 = fmus(model)
    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(fmu3))
    by_vr3 = {v.valueReference: v for v in md3.modelVariables}
    for v2 in md2.modelVariables:
        v3 = by_vr3.pop(v2.valueReference)
        assert (v3.name, v3.causality, v3.description) == (v2.name, v2.causality, v2.description)
        assert v3.type == FMI3_TYPE[v2.type], v2.name
        assert v3.variability == v2.variability, v2.name
        if v2.type == "Real":
            assert v3.unit == v2.unit and v3.displayUnit == DISPLAY.get(v2.unit), v2.name
        if v2.start is not None:
            convert = {"Real": float, "Integer": int, "Boolean": lambda s: s in (True, "true", "1")}[v2.type]
            # exact for the pythonfmu FMUs too: fmu_src/build.py rewrites pythonfmu's %.16g Real start
            # values (10 deg: 0.1745329251994329 for 0.17453292519943295) to the defaults' repr
            assert convert(v3.start) == convert(v2.start), v2.name
    # beside the FMI 2.0 variables: the independent time and the array outputs
    time = [v for v in by_vr3.values() if v.causality == "independent"]
    assert [v.name for v in time] == ["time"]
    arrays = {v.name: v for v in by_vr3.values() if v.causality == "output"}
    assert set(by_vr3.values()) == set(time) | set(arrays.values())
    names2 = {v.name for v in md2.modelVariables if v.causality == "output"}
    expected = {name for name, elements in (("tau", {"tau1", "tau2"}),
                                           ("tau_applied", {"tau1_applied", "tau2_applied"}))
                if elements <= names2}
    assert set(arrays) == expected
    assert all(int(v.dimensions[0].start) == 2 for v in arrays.values())

    def dependencies(md):
        return {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}

    deps3 = dependencies(md3)
    assert {k: d for k, d in deps3.items() if k not in arrays} == dependencies(md2)
    for name in arrays:   # an array output depends on what its elements depend on
        elements = {"tau": ("tau1", "tau2"), "tau_applied": ("tau1_applied", "tau2_applied")}[name]
        assert deps3[name] == sorted({d for e in elements for d in deps3[e]})
    units3 = {u.name: u for u in md3.unitDefinitions}
    assert [d.factor for d in units3["rad"].displayUnits] == [180.0 / math.pi]


def _drive(opened, model, steps, seed, t0=0.0):
    """Random inputs into the FMU, all scalar Real and Integer outputs after each step."""
    md = opened.description
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    outputs = [v for v in md.modelVariables if v.causality == "output" and not getattr(v, "dimensions", None)]
    reals = [v.valueReference for v in outputs if v.type in ("Real", "Float64")]
    ints = [v.valueReference for v in outputs if v.type in ("Integer", "Int32")]
    fmi3 = md.fmiVersion.startswith("3")
    get_real = opened.slave.getFloat64 if fmi3 else opened.slave.getReal
    get_int = opened.slave.getInt32 if fmi3 else opened.slave.getInteger
    set_real = opened.slave.setFloat64 if fmi3 else opened.slave.setReal
    rng = np.random.default_rng(seed)
    scale = 0.2 if "Controller" in model else 3.0
    rows = []
    t = t0
    for _ in range(steps):
        if inputs:
            set_real([v.valueReference for v in inputs], list(scale * rng.standard_normal(len(inputs))))
        rows.append(list(get_real(reals)) + [float(i) for i in (get_int(ints) if ints else [])])
        opened.slave.doStep(t, DT)
        t += DT
    return np.array(rows)


START_VALUES = {"FTLMPlant": {"m_payload": 0.1, "substeps": 3}, "FTLMPlantNative": {"m_payload": 0.1},
                "Reference": {"mode1_shaper_1": 3, "waveform_2": 2},
                "ReferenceNative": {"mode1_shaper_1": 3, "waveform_2": 2},
                "FixedTimeController": {"K11_1": 30.0, "barrier_guard": 1},
                "FixedTimeControllerNative": {"K11_1": 30.0, "barrier_guard": 1}}


@pytest.mark.parametrize("model", PYTHON_MODELS + NATIVE_MODELS)
def test_same_floats_as_the_fmi2_fmu(fmus, model):
    fmu2, fmu3 = fmus(model)
    runs = []
    for opener, path in ((OpenedFMU, fmu2), (OpenedFMU3, fmu3)):
        opened = opener(str(path))
        try:
            opened.initialize(START_VALUES.get(model))
            runs.append(_drive(opened, model, 400, seed=11))
        finally:
            opened.close()
    assert runs[0].shape == runs[1].shape and np.isfinite(runs[0]).all()
    assert np.array_equal(runs[0], runs[1])


@pytest.mark.parametrize("model", ("FTLMPlant", "FixedTimeController", "FTLMPlantNative",
                                   "FixedTimeControllerNative"))
def test_fmu_state_round_trip_is_bit_exact(fmus, model):
    _, fmu3 = fmus(model)
    opened = OpenedFMU3(str(fmu3))
    try:
        opened.initialize(START_VALUES.get(model))
        _drive(opened, model, 50, seed=2)
        state = opened.slave.getFMUState()
        first = _drive(opened, model, 100, seed=3, t0=50 * DT)
        opened.slave.setFMUState(state)
        second = _drive(opened, model, 100, seed=3, t0=50 * DT)
        opened.slave.freeFMUState(state)
    finally:
        opened.close()
    assert np.array_equal(first, second)


@pytest.mark.parametrize("model, outputs", [("FixedTimeController", ("tau1", "tau2")),
                                            ("FixedTimeControllerNative", ("tau1", "tau2")),
                                            ("FTLMPlant", ("tau1_applied", "tau2_applied")),
                                            ("FTLMPlantNative", ("tau1_applied", "tau2_applied"))])
def test_array_outputs_and_time_are_read_only_views(fmus, model, outputs):
    _, fmu3 = fmus(model)
    opened = OpenedFMU3(str(fmu3))
    array = "tau" if outputs[0] == "tau1" else "tau_applied"
    try:
        opened.initialize(START_VALUES.get(model))
        _drive(opened, model, 20, seed=4)
        vr = opened.vr
        assert opened.slave.getFloat64([vr[array]], 2) == opened.get(*outputs)
        assert opened.slave.getFloat64([vr["time"]]) == pytest.approx([20 * DT], abs=1e-15)
        mixed = opened.slave.getFloat64([vr[outputs[1]], vr[array], vr["time"]], 4)
        assert mixed[:3] == [opened.get(outputs[1])[0], *opened.get(*outputs)]
        try:
            opened.slave.setFloat64([vr["time"]], [1.0])
        except FMICallException as e:   # the native FMU returns fmi3Error; pythonfmu3 can only log
            assert e.status == 3
        assert "time" in opened.log_text() and "cannot be set" in opened.log_text()
    finally:
        opened.close()


@pytest.mark.parametrize("model, name", [("FTLMPlant", "tau2"), ("FixedTimeController", "theta1_ref"),
                                         ("FTLMPlantNative", "tau1"), ("PSFControllerNative", "dtheta2")])
def test_non_finite_input_refused_with_fmi3_error_naming_it(fmus, model, name):
    """fmi3Error from the pythonfmu3 FMUs too: unlike pythonfmu, pythonfmu3 passes a status from Python."""
    _, fmu3 = fmus(model)
    opened = OpenedFMU3(str(fmu3))
    try:
        opened.initialize(START_VALUES.get(model))
        _drive(opened, model, 5, seed=1)
        outputs = [v.name for v in opened.description.modelVariables
                   if v.causality == "output" and v.type == "Float64" and not v.dimensions]
        before = opened.get(*outputs)
        opened.set(name, math.nan)
        with pytest.raises(FMICallException) as raised:
            opened.slave.doStep(5 * DT, DT)
        assert raised.value.status == 3
        assert f"non-finite input {name}" in opened.log_text()
        if model in NATIVE_MODELS:   # after fmi3Error only reset, terminate or free (FMI 3.0 section 2.3.1)
            with pytest.raises(FMICallException):
                opened.get(*outputs)
        elif "Controller" not in model:   # a controller's outputs follow its inputs
            assert opened.get(*outputs) == before
    finally:
        opened.close()


@pytest.mark.parametrize("model, name, value", [("FTLMPlant", "Ks2", -1.0), ("FTLMPlantNative", "Ks2", -1.0),
                                                ("Reference", "mode1_zeta_1", -0.02),
                                                ("ReferenceNative", "mode1_zeta_1", -0.02)])
def test_invalid_parameter_logged_naming_it_and_steps_refused(fmus, model, name, value):
    _, fmu3 = fmus(model)
    opened = OpenedFMU3(str(fmu3))
    try:
        try:
            opened.initialize({name: value})
        except FMICallException as e:   # native: fmi3Error; pythonfmu3 can only log from initialization
            assert model in NATIVE_MODELS and e.status == 3
        errors = [text for status, text in opened.messages if status == 3]
        assert errors and "invalid parameter" in errors[0] and name in errors[0]
        with pytest.raises(FMICallException) as raised:
            opened.slave.doStep(0.0, DT)
        assert raised.value.status == 3
    finally:
        opened.close()


def test_python_fmu_logs_calls_of_types_it_has_not_instead_of_failing(fmus):
    """pythonfmu3's defaults raise for Int64/UInt64/String value references (fmi3Fatal)."""
    _, fmu3 = fmus("FTLMPlant")
    opened = OpenedFMU3(str(fmu3))
    try:
        opened.initialize()
        vr = opened.vr["Ks1"]
        opened.slave.getInt64([vr])
        opened.slave.getUInt64([vr])
        opened.slave.getString([vr])
        assert opened.log_text().count("this FMU has no") == 3
        opened.slave.doStep(0.0, DT)   # the instance still works
    finally:
        opened.close()


def test_reference_start_time(fmus):
    """pythonfmu3 0.3.4 does not pass startTime to Python: the FMI 3.0 Reference warns at its
    first step and follows the communication points from then on; ReferenceNative has it."""
    start = 3.25
    outputs = ["theta1_ref", "dtheta2_ref", "ddtheta1_ref"]
    runs = {}
    for key, (opener, path) in {"py2": (OpenedFMU, fmus("Reference")[0]), "py3": (OpenedFMU3, fmus("Reference")[1]),
                                "c2": (OpenedFMU, fmus("ReferenceNative")[0]),
                                "c3": (OpenedFMU3, fmus("ReferenceNative")[1])}.items():
        opened = opener(str(path))
        try:
            opened.initialize(start_time=start)
            rows = [opened.get(*outputs)]
            for k in range(30):
                opened.slave.doStep(start + k * DT, DT)
                rows.append(opened.get(*outputs))
            runs[key] = (np.array(rows), opened.log_text())
        finally:
            opened.close()
    assert np.array_equal(runs["c3"][0], runs["c2"][0])
    assert np.array_equal(runs["py3"][0][1:], runs["py2"][0][1:])
    assert not np.array_equal(runs["py3"][0][0], runs["py2"][0][0])   # the t = 0 reference
    assert "first fmi3DoStep at t = 3.25" in runs["py3"][1] and "startTime" in runs["py3"][1]


def _csv_bytes(ssp, tmp_path, name, stop_time):
    from ftlm_cosim.master import simulate

    out = tmp_path / f"{name}.csv"
    simulate(ssp, stop_time=stop_time, output=out, progress=False)
    return out.read_bytes()


def test_fmi3_system_gives_the_fmi2_system_csv_bit_for_bit_over_20_s(built_products, tmp_path):
    fmi2 = _csv_bytes(built_products["FTLM"], tmp_path, "fmi2", 20.0)
    fmi3 = _csv_bytes(built_products["FTLM_fmi3"], tmp_path, "fmi3", 20.0)
    assert fmi2.count(b"\n") == 20002 and fmi3 == fmi2


@pytest.mark.parametrize("system", ["FTLM_native", "FTLM_PSF_native"])
def test_all_native_fmi3_systems_equal_their_fmi2_twins_over_20_s(fmus, built_products, tmp_path, system):
    fmus("FTLMPlantNative")   # skips without a C compiler
    assert _csv_bytes(built_products[f"{system}_fmi3"], tmp_path, "c3", 20.0) == \
        _csv_bytes(built_products[system], tmp_path, "c2", 20.0)


def test_psf_fmi3_system_and_a_mixed_system_equal_their_fmi2_twins(fmus, built_products, tmp_path):
    from ssp.replace import replace_component

    assert _csv_bytes(built_products["FTLM_PSF_fmi3"], tmp_path, "psf3", 2.0) == \
        _csv_bytes(built_products["FTLM_PSF"], tmp_path, "psf2", 2.0)
    # FMI 2.0 pythonfmu controller with FMI 3.0 native plant and reference, against all FMI 2.0
    csv = {}
    for version, index in ((2, 0), (3, 1)):
        ssp = replace_component(built_products["FTLM"], "plant", fmus("FTLMPlantNative")[index], {},
                                tmp_path / f"mixed{version}.ssp")
        ssp = replace_component(ssp, "reference", fmus("ReferenceNative")[index], {}, ssp)
        csv[version] = _csv_bytes(ssp, tmp_path, f"mixed{version}", 2.0)
    assert csv[3] == csv[2]


def test_ssp_connectors_are_the_scalars(built_products):
    """SSP 1.0 connectors are scalars: the FMI 3.0 arrays and time are not connectors."""
    from ssp.package import SSPPackage

    with SSPPackage(built_products["FTLM_fmi3"]) as pkg:
        connectors = {k.name: k.type for k in pkg.components["controller"].connectors.values()}
        assert "tau" not in connectors and "time" not in connectors
        assert connectors["tau1"] == "Real" and connectors["barrier_guard"] == "Integer"
        assert pkg.components["plant"].model_description.fmiVersion == "3.0"


def test_replace_refuses_an_array_for_a_scalar_connection(built_products, tmp_path):
    from ftlm_io.errors import FtlmError
    from ssp.replace import replace_component

    with pytest.raises(FtlmError, match="tau1.*FMI 3.0 array variable"):
        replace_component(built_products["FTLM"], "controller", built_products["fmi3:FixedTimeController"],
                          {"tau1": "tau"}, tmp_path / "x.ssp")


def test_build_fmi3_only_in_a_fresh_process(tmp_path):
    """``ftlm build --fmi 3`` alone: each pythonfmu3 build imports the slave's package from
    pythonfmu3's temporary copy, so the next FMU's package must not be looked up through
    the import system (fmu_src.build.package_dir)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "ftlm.cli", "build", "--fmi", "3", "--output-dir", str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert {p.name for p in (tmp_path / "fmus3").glob("*.fmu")} >= {f"{m}.fmu" for m in PYTHON_MODELS}
    assert not (tmp_path / "fmus").exists() and not (tmp_path / "FTLM.ssp").exists()
    assert (tmp_path / "FTLM_fmi3.ssp").is_file() and (tmp_path / "FTLM_PSF_fmi3.ssp").is_file()


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_master_ends_the_run_when_an_fmi3_fmu_requests_terminate_simulation(fmus, built_products, tmp_path,
                                                                            coupling):
    """fmi3DoStep's terminateSimulation (ours never set it): the compiled loop reports it as an
    error with the reason, so the run stops like after fmi3Error, with the rows up to the step kept
    (those of a clean run, bit for bit)."""
    from fmpy.util import read_csv

    from ftlm_cosim.master import Simulation
    from ftlm_cosim.stepping import FMI3_DO_STEP
    from ftlm_io.errors import FtlmError

    fmus("FTLMPlantNative")   # skips without a C compiler
    ssp = built_products["FTLM_native_fmi3"]
    with Simulation(ssp) as sim:
        clean = sim.run(stop_time=0.01, coupling=coupling).data
    with Simulation(ssp) as sim:
        plant = sim._by_name["plant"]
        assert plant.fmi_version == 3
        real = plant.do_step

        def do_step(instance, t, h, no_set_prior, event, terminate, early, last_time):
            status = real(instance, t, h, no_set_prior, event, terminate, early, last_time)
            if t >= 0.005 - 1e-12:   # the FMU asks to stop after a successful step from 5 ms
                terminate[0] = True
            return status
        plant.do_step = FMI3_DO_STEP(do_step)
        out = tmp_path / "r.csv"
        with pytest.raises(FtlmError) as raised:
            sim.run(stop_time=0.01, coupling=coupling, output=out, flush_rows=2)
        assert plant.failed == 3   # so no fmi3Terminate: the FMU may only be reset or freed
    assert str(raised.value) == ("component plant: fmi3DoStep returned error at t = 0.005 s: "
                                 "the FMU requested terminateSimulation at t = 0.006")
    partial = read_csv(tmp_path / "r.ftlm-partial.csv")
    assert len(partial) == 6   # t = 0 .. 5 ms: the row at 5 ms is recorded before the step from it
    for j, name in enumerate(sim.columns):
        assert np.array_equal(partial[name], clean[:6, j]), name
