"""The native C controllers FixedTimeControllerNative and PSFControllerNative:
the pythonfmu controllers' interface, bit-identical outputs to ftlm_controller (fed inputs
recorded in a closed loop, every output compared), fmi2Error where the Python FMUs can only
discard, FMU state, and the closed loop through the master: the same CSV as the Python SSP."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.util import read_csv

from fmu_tools import OpenedFMU, assert_parameter_refused
from ftlm_controller import PSFController, PSFGains
from ftlm_controller.gains import FixedTimeGains
from ftlm_controller.sampled import SampledData
from ftlm_controller.variants import make_fixed_time
from session_cache import shared
from test_interop_support import product  # noqa: F401

MEASUREMENTS = ["theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2"]
REFERENCES = ["theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref"]
INPUTS = MEASUREMENTS + REFERENCES
FT_DIAGNOSTICS = [f"{name}_{j}" for name in ("f1", "f2", "lambda1", "dlambda1", "barrier", "nn_dynamics",
                                             "nn_deadzone", "weight_norm", "weight_tau_norm") for j in (1, 2)]
FT_OUTPUTS = ["tau1", "tau2"] + FT_DIAGNOSTICS
VARIANT_NAMES = ("variant", "beta_1", "beta_2", "gamma_1", "gamma_2")
SAMPLED_NAMES = tuple(SampledData().as_dict())
IMPLICIT_DELAYED = SampledData().as_dict()                     # the FMUs' defaults
IMPLICIT_DIRECT = SampledData(computation_delay=0).as_dict()
EXPLICIT_DELAYED = SampledData(discretisation_1=0, discretisation_2=0).as_dict()
PAIRS = {"fixed_time": ("FixedTimeController", "FixedTimeControllerNative"),
         "psf": ("PSFController", "PSFControllerNative")}
STOP_TIME = 20.0
H = 1e-3


def _bits(a) -> np.ndarray:
    """Bit patterns, so that -0.0 and 0.0 (and NaN payloads) count as different."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


# ------------------------------------------------------------------ interface
def _variables(path):
    md = read_model_description(str(path))
    rows = [(v.name, v.valueReference, v.causality, v.variability, v.type, v.unit,
             None if v.start is None else float(v.start), v.description) for v in md.modelVariables]
    outputs = {o.variable.name: sorted(d.name for d in o.dependencies) for o in md.outputs}
    initial = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.initialUnknowns}
    return rows, outputs, initial


@pytest.mark.parametrize("kind", sorted(PAIRS))
def test_native_controller_has_the_python_controllers_interface(product, kind):
    python, native = PAIRS[kind]
    rows, outputs, initial = _variables(product[native])
    assert (rows, outputs, initial) == _variables(product[python])
    assert [r[0] for r in rows if r[2] == "input"] == INPUTS
    assert outputs["tau1"] == sorted(INPUTS)      # direct feedthrough, as declared by the Python FMU


# fmpy validate: tests/test_native_fmus.py::test_fmpy_validate_finds_no_problems (every native model)


# ------------------------------------------------------------------ the closed loop through the master
# parameter set -> its closed loop (the Python SSP) and the same with the native controller, 20 s
CLOSED_LOOP_SETS = {"fixed_time": ("paper-simulation", "paper-experiment", "tuned-simulation", "virtual-rig"),
                    "psf": ("paper-experiment", "tuned-simulation")}   # tuned: PSF on the composite output


@pytest.fixture(scope="module")
def closed_loops(product, tmp_path_factory):
    """(kind, set) -> (Python CSV, native CSV) of ``ftlm run`` over 20 s, run on first use, once per
    session for every xdist worker."""
    from ftlm_cosim.master import Simulation
    from ssp.replace import replace_component

    tmp = tmp_path_factory.mktemp("native-controllers")
    ssps = {"fixed_time": product["FTLM"], "psf": product["FTLM_PSF"]}
    sims = {}

    def make(kind, parameter_set, folder):
        for which in ("python", "native"):
            if (kind, which) not in sims:
                ssp = ssps[kind]
                if which == "native":
                    ssp = replace_component(ssp, "controller", product[PAIRS[kind][1]], {},
                                            tmp / f"{kind}_native.ssp")
                sims[kind, which] = Simulation(ssp)
        paths = []
        for which in ("python", "native"):
            out = folder / f"{kind}_{parameter_set}_{which}.csv"
            sims[kind, which].run(stop_time=STOP_TIME, step_size=H, parameter_set=parameter_set, output=out)
            paths.append(str(out))
        return paths

    def run(kind, parameter_set):
        paths = shared(tmp_path_factory, f"native-controllers-{kind}-{parameter_set}",
                       lambda folder: make(kind, parameter_set, folder))
        return tuple(Path(p) for p in paths)

    yield run
    for sim in sims.values():
        sim.close()


@pytest.mark.parametrize("kind, parameter_set", [(k, s) for k, sets in CLOSED_LOOP_SETS.items() for s in sets])
def test_closed_loop_with_the_native_controller_gives_the_python_ssps_csv(closed_loops, kind, parameter_set):
    python_csv, native_csv = closed_loops(kind, parameter_set)
    text = python_csv.read_bytes()
    assert text.count(b"\n") == 1 + round(STOP_TIME / H) + 1
    assert native_csv.read_bytes() == text     # byte for byte: every recorded signal, 20 s at 1 ms


# ------------------------------------------------------------------ replay: native FMU vs the package
def _replay_native(path, inputs, start_values, outputs):
    fmu = OpenedFMU(str(path))
    try:
        fmu.initialize(start_values)
        refs_in = [fmu.vr[n] for n in INPUTS]
        refs_out = [fmu.vr[n] for n in outputs]
        status_ref = [fmu.vr["barrier_status"]] if "barrier_status" in fmu.vr else None
        rows, status = [], []
        for k, row in enumerate(inputs):
            fmu.slave.setReal(refs_in, list(row))
            rows.append(fmu.slave.getReal(refs_out))
            if status_ref:
                status.append(fmu.slave.getInteger(status_ref)[0])
            fmu.slave.doStep(k * H, H)
        return np.array(rows), status, fmu.messages
    finally:
        fmu.close()


def _replay_fixed_time_law(inputs, start_values):
    """ftlm_controller driven as fmu_src/fixed_time_slave.py drives it."""
    values = dict(start_values)
    gains = FixedTimeGains.from_dict({k: v for k, v in values.items()
                                      if k not in VARIANT_NAMES and k not in SAMPLED_NAMES})
    sampling = SampledData.from_dict({k: v for k, v in values.items() if k in SAMPLED_NAMES})
    law = make_fixed_time(gains, int(values.get("variant", 0)),
                          (values.get("beta_1", 0.0), values.get("beta_2", 0.0)),
                          (values.get("gamma_1", 0.0), values.get("gamma_2", 0.0)), sampling)
    full_api = getattr(law, "uses_deflection", False) or sampling.computation_delay
    rows, status = [], []
    for row in inputs:
        th, dth, al, dal = row[0:2], row[2:4], row[4:6], row[6:8]
        thd, dthd, ddthd = row[8:10], row[10:12], row[12:14]
        if full_api:   # the deflections, or the delay (no compute_flat)
            tau = law.compute(th, dth, thd, dthd, ddthd, al, dal)
        else:
            tau = law.compute_flat(th[0], th[1], dth[0], dth[1], thd[0], thd[1], dthd[0], dthd[1],
                                   ddthd[0], ddthd[1])
        rows.append([float(tau[0]), float(tau[1]), *law.diagnostic_values()])
        status.append(law.barrier_status)
        law.advance(H)
    return np.array(rows), status


def _recorded_inputs(csv_path):
    r = read_csv(str(csv_path))
    return np.column_stack([r[f"controller.{n}"] for n in INPUTS])


def _set_values(parameter_set):
    """The fixed-time controller's values in a shipped parameter set (which also holds PSF gains)."""
    from ftlm.parameter_sets import SSP_PARAMETER_SETS

    names = set(FixedTimeGains().as_dict()) | set(VARIANT_NAMES) | set(SAMPLED_NAMES)
    values = {k.split(".", 1)[1]: v for k, v in SSP_PARAMETER_SETS[parameter_set].items()
              if k.startswith("controller.")}
    return {k: v for k, v in values.items() if k in names}


@pytest.mark.parametrize("parameter_set, extra", [
    ("paper-simulation", {}),
    ("tuned-simulation", {}),                       # variant 1, the composite output
    ("paper-simulation", {"xi_2": 3.0, "xi_tau_1": 2.5}),   # four distinct basis layers
    ("paper-simulation", {"barrier_guard": 1, "k_b_1": 0.02, "k_b_2": 0.005}),   # saturated barrier
    ("paper-simulation", IMPLICIT_DELAYED),         # the FMUs' defaults: implicit, computation delay
    ("paper-simulation", IMPLICIT_DIRECT),          # implicit, direct feedthrough
    ("paper-simulation", EXPLICIT_DELAYED),         # the law as written with the delay compensated
    ("tuned-simulation", IMPLICIT_DELAYED),         # composite output, implicit, delay
    ("paper-simulation", {**IMPLICIT_DELAYED, "barrier_guard": 1, "k_b_1": 0.02, "k_b_2": 0.005}),
    ("paper-simulation", {**IMPLICIT_DIRECT, "nominal_inertia_2": 0.002, "nominal_damping_1": 2.8,
                          "nominal_deadzone_right_2": 0.5, "nominal_deadzone_left_1": -0.7,
                          "nominal_deadzone_slope_1": 1.2}),   # the nominal model's parameters reach C
])
def test_native_fixed_time_reproduces_the_package_on_recorded_inputs(product, closed_loops, parameter_set, extra):
    """Every output (torque, 18 diagnostics, barrier_status) equal to the last bit, at every step
    of 20 s of inputs recorded in the Python closed loop of that parameter set."""
    recorded, _ = closed_loops("fixed_time", parameter_set)
    inputs = _recorded_inputs(recorded)
    start_values = {**_set_values(parameter_set), **extra}
    native, native_status, messages = _replay_native(product["FixedTimeControllerNative"], inputs, start_values,
                                                     FT_OUTPUTS)
    python, python_status = _replay_fixed_time_law(inputs, start_values)
    assert native.shape == python.shape == (len(inputs), len(FT_OUTPUTS))
    mismatch = np.nonzero((_bits(native) != _bits(python)).any(axis=1))[0]
    assert mismatch.size == 0, (f"first mismatch at step {mismatch[0]}: "
                                f"{[FT_OUTPUTS[j] for j in np.nonzero(native[mismatch[0]] != python[mismatch[0]])[0]]}")
    assert native_status == python_status
    assert np.abs(python[:, FT_OUTPUTS.index("weight_norm_1")]).max() > 0   # the networks adapted
    if extra.get("barrier_guard") == 1:
        assert max(python_status) == 1 and min(python_status) == 0        # the saturation was exercised
        warnings = [text for level, text in messages if level == 1]
        assert len(warnings) == 1 and "saturated barrier" in warnings[0]   # once, as the Python FMU


def test_native_psf_reproduces_the_package_on_recorded_inputs(product, closed_loops):
    recorded, _ = closed_loops("psf", "paper-experiment")
    inputs = _recorded_inputs(recorded)
    gains = PSFGains.paper_experiment()
    native, _, _ = _replay_native(product["PSFControllerNative"], inputs, gains.as_dict(),
                                  ["tau1", "tau2", "f1_1", "f1_2"])
    law = PSFController(gains)
    python = []
    for row in inputs:
        tau = law.compute(row[0:2], row[2:4], row[8:10], row[10:12], row[12:14])
        python.append([tau[0], tau[1], law.f1[0], law.f1[1]])
    assert np.array_equal(_bits(native), _bits(np.array(python)))


# ------------------------------------------------------------------ FMU state
def test_native_fixed_time_state_round_trip_includes_the_weights(product, closed_loops):
    inputs = _recorded_inputs(closed_loops("fixed_time", "paper-simulation")[0])[:800]
    fmu = OpenedFMU(str(product["FixedTimeControllerNative"]))
    try:
        fmu.initialize()
        refs_in = [fmu.vr[n] for n in INPUTS]
        refs_out = [fmu.vr[n] for n in FT_OUTPUTS]

        def run(rows, k0):
            out = []
            for k, row in enumerate(rows):
                fmu.slave.setReal(refs_in, list(row))
                out.append(fmu.slave.getReal(refs_out))
                fmu.slave.doStep((k0 + k) * H, H)
            return np.array(out)

        run(inputs[:300], 0)
        state = fmu.slave.getFMUstate()
        first = run(inputs[300:], 300)
        fmu.slave.setFMUstate(state)
        second = run(inputs[300:], 300)
        fmu.slave.freeFMUstate(state)
    finally:
        fmu.close()
    assert first[-1, FT_OUTPUTS.index("weight_norm_1")] > 0.0     # the weights adapted: the state mattered
    assert np.array_equal(_bits(first), _bits(second))


# ------------------------------------------------------------------ errors: fmi2Error, naming the value
def _violating(fmu, guard):
    # the law as written: the violation is seen at the get (direct feedthrough)
    fmu.initialize({"barrier_guard": guard, "k_b_1": 0.1, **SampledData.as_written().as_dict()})
    fmu.slave.setReal([fmu.vr[n] for n in INPUTS], [0.3] + [0.0] * 13)   # |f1_1| = 0.3 rad > k_b_1
    return fmu.get("tau1", "tau2"), fmu.slave.getInteger([fmu.vr["barrier_status"]])[0]


def test_barrier_trip_with_guard_0_is_an_fmi2error_of_the_step(product):
    fmu = OpenedFMU(str(product["FixedTimeControllerNative"]))
    try:
        tau, status = _violating(fmu, guard=0)
        assert status == 1 and tau == [0.0, 0.0]                 # 0 until the step fails, as the Python FMU
        with pytest.raises(FMICallException) as e:
            fmu.slave.doStep(0.0, H)
        assert e.value.status == 3                                # fmi2Error, not fmi2Discard
        errors = [text for level, text in fmu.messages if level == 3]
        assert any("fmi2DoStep" in t and "|f1_1| = |0.29999999999999999 - 0| = 0.29999999999999999 rad >= "
                   "k_b_1 = 0.10000000000000001 rad" in t for t in errors), errors
        with pytest.raises(FMICallException):                     # and the instance stays failed
            fmu.slave.doStep(H, H)
        assert all(map(math.isnan, fmu.get("tau1", "tau2")))      # readable: a host that ignores the
        assert fmu.slave.getInteger([fmu.vr["barrier_status"]]) == [1]   # error sees the stop
    finally:
        fmu.close()


def test_barrier_trip_with_guard_1_warns_once_and_continues(product):
    fmu = OpenedFMU(str(product["FixedTimeControllerNative"]))
    try:
        tau, status = _violating(fmu, guard=1)
        assert status == 1 and all(map(math.isfinite, tau)) and tau[0] != 0.0
        for k in range(3):
            fmu.slave.setReal([fmu.vr["theta2"]], [0.01 * k])
            fmu.get("tau1")
            fmu.slave.doStep(k * H, H)
        warnings = [text for level, text in fmu.messages if level == 1]
        assert len(warnings) == 1 and "saturated barrier" in warnings[0] and "joint 1" in warnings[0]
    finally:
        fmu.close()


@pytest.mark.parametrize("model", ["FixedTimeControllerNative", "PSFControllerNative"])
def test_non_finite_input_is_an_fmi2error_naming_it(product, model):
    fmu = OpenedFMU(str(product[model]))
    try:
        fmu.initialize()
        fmu.set("dtheta2_ref", math.nan)
        assert all(map(math.isfinite, fmu.get("tau1", "tau2")))   # no NaN handed on
        with pytest.raises(FMICallException) as e:
            fmu.slave.doStep(0.0, H)
        assert e.value.status == 3
        assert "non-finite input dtheta2_ref = nan" in fmu.log_text()
    finally:
        fmu.close()


@pytest.mark.parametrize("model, name, value, expected", [
    ("FixedTimeControllerNative", "K11_2", -3.0, "K11_2 = -3: must be > 0"),
    ("FixedTimeControllerNative", "mu_1", -0.5, "mu_1 = -0.5: must be >= 0"),
    ("FixedTimeControllerNative", "xi_tau_2", math.inf, "xi_tau_2 = inf: must be finite"),
    ("FixedTimeControllerNative", "barrier_guard", 2, "barrier_guard = 2: must be 0 (stop) or 1 (saturate)"),
    ("FixedTimeControllerNative", "variant", 3, "variant = 3: must be 0 (as written) or 1 (composite output)"),
    ("FixedTimeControllerNative", "beta_1", math.nan, "beta_1 = nan: must be finite"),
    ("PSFControllerNative", "K1_2", 0.0, "K1_2 = 0: must be > 0"),
    ("PSFControllerNative", "K2_1", -1.0, "K2_1 = -1: must be >= 0"),
    ("PSFControllerNative", "variant", 3, "variant = 3: must be 0 (as written) or 1 (composite output)"),
    ("PSFControllerNative", "gamma_2", math.nan, "gamma_2 = nan: must be finite"),
])
def test_invalid_parameter_is_an_fmi2error_naming_it(product, model, name, value, expected):
    assert_parameter_refused(product[model], name, value, f"invalid parameter: {expected}")


# ------------------------------------------------------------------ a host without Python
HOST = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e; (void)n; (void)s; (void)c; fprintf(stderr, "%s\n", m);
}
#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) return 3;
/* argv: library, GUID; stdin: rows of 14 inputs (value references 0-13, %la); stdout: tau1 tau2 (%a) */
int main(int argc, char **argv) {
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    fmi2ValueReference in[14], out[2] = {14, 15};
    fmi2Real u[14], tau[2];
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    int k = 0, i;
    if (argc < 3 || !lib) { printf("dlopen failed: %s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    for (i = 0; i < 14; i++) in[i] = (fmi2ValueReference)i;
    c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2True);
    if (!c) return 4;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 5;
    for (;;) {
        for (i = 0; i < 14; i++) if (scanf("%la", &u[i]) != 1) goto done;
        if (fmi2SetReal(c, in, 14, u) != fmi2OK || fmi2GetReal(c, out, 2, tau) != fmi2OK) return 6;
        printf("%a %a\n", tau[0], tau[1]);
        if (fmi2DoStep(c, k * 1e-3, 1e-3, fmi2True) != fmi2OK) return 7;
        k++;
    }
done:
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    return 0;
}
"""


def test_a_host_without_python_runs_the_native_controller(product, closed_loops, tmp_path):
    """A C program (no Python in the process, no PYTHONHOME/PYTHONPATH/LD_PRELOAD) steps
    FixedTimeControllerNative over 5 s of recorded inputs: the torques equal the package's."""
    import shutil
    import subprocess
    import sys
    import zipfile

    import fmpy

    if not sys.platform.startswith("linux") or shutil.which("cc") is None:
        pytest.skip("needs Linux and cc")
    src = tmp_path / "host.c"
    src.write_text(HOST)
    exe = tmp_path / "host"
    subprocess.run(["cc", "-std=c99", "-I", str(fmpy.__path__[0] + "/c-code"), str(src), "-o", str(exe), "-ldl"],
                   check=True, capture_output=True)
    model = "FixedTimeControllerNative"
    refs = {v.name: v.valueReference for v in read_model_description(str(product[model])).modelVariables}
    assert [refs[n] for n in INPUTS + ["tau1", "tau2"]] == list(range(16))     # as the host assumes
    with zipfile.ZipFile(product[model]) as zf:
        zf.extractall(tmp_path / model)
        guid = zf.read("modelDescription.xml").decode().split('guid="')[1].split('"')[0]
    lib = tmp_path / model / "binaries" / fmpy.platform / f"{model}.so"
    inputs = _recorded_inputs(closed_loops("fixed_time", "paper-simulation")[0])[:5000]
    run = subprocess.run([str(exe), str(lib), guid], input="\n".join(" ".join(x.hex() for x in row) for row in inputs),
                         capture_output=True, text=True, env={"PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stdout[-500:] + run.stderr[-500:]
    host = np.array([[float.fromhex(x) for x in line.split()] for line in run.stdout.splitlines()])
    python, _ = _replay_fixed_time_law(inputs, {})
    assert host.shape == (len(inputs), 2)
    assert np.array_equal(_bits(host), _bits(python[:, :2]))
