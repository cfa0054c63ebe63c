"""The native (C) FMUs: generated files, validation, bit-level agreement with the
Python plant, error handling, and loading from a host without Python."""
from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_tools import OpenedFMU
from ftlm_native.build import NATIVE_MODELS
from ftlm_plant import PlantParameters
from test_interop_support import product  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent
OUTPUTS = ("theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2",
           "tau1_applied", "tau2_applied", "tip_x", "tip_y")


def _models():
    from ftlm_native import models

    return models


def test_generated_files_are_up_to_date():
    models = _models()
    for name in models.MODELS:
        for path, text in models.generated_files(name).items():
            assert path.read_text() == text, f"{path} is stale: run python -m ftlm_native.models"


def test_native_parameters_match_plant_parameters(product):
    # every field of ftlm_plant.PlantParameters (sensor models and friction included), same units and defaults
    fields = {f.name: f for f in dataclasses.fields(PlantParameters)}
    opened = OpenedFMU(str(product["FTLMPlantNative"]))
    try:
        params = [v for v in opened.description.modelVariables if v.causality == "parameter"]
        assert [v.name for v in params] == list(fields)
        for v in params:
            f = fields[v.name]
            assert float(v.start in ("true", True) if v.type == "Boolean" else v.start) == float(f.default), v.name
            if v.type == "Real":
                assert v.unit == f.metadata["unit"], v.name
    finally:
        opened.close()


@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_fmpy_validate_finds_no_problems(product, model):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(product[model])) == []
    with zipfile.ZipFile(product[model]) as zf:
        names = zf.namelist()
    # a complete source FMU: any host can rebuild the binary
    assert f"sources/{model}.c" in names and "sources/fmi2Functions.h" in names and "sources/fmi2_slave.h" in names
    assert "sources/slave_common.h" in names   # the part of the slave layer both FMI versions share
    assert "sources/ieee_math.h" in names      # exp, log1p, cbrt from IEEE basic operations


def test_fixed_time_controller_rebuilds_from_its_own_sources(product, tmp_path):
    """The source FMU compiles with nothing but its sources/ (ieee_math.h included)."""
    from ftlm_native.build import c_compiler, compiler_flags

    if c_compiler() is None:
        pytest.skip("no C compiler")
    with zipfile.ZipFile(product["FixedTimeControllerNative"]) as zf:
        zf.extractall(tmp_path)
    sources = tmp_path / "sources"
    subprocess.run([c_compiler(), *compiler_flags(), "-I", str(sources), "-o", str(tmp_path / "rebuilt.so"),
                    str(sources / "FixedTimeControllerNative.c"), "-lm"], check=True, capture_output=True)


def _run(path, torques, start_values=None, outputs=OUTPUTS, h=1e-3):
    fmu = OpenedFMU(str(path))
    try:
        fmu.initialize(start_values)
        rows = []
        for k, (t1, t2) in enumerate(torques):
            fmu.slave.setReal([fmu.vr["tau1"], fmu.vr["tau2"]], [t1, t2])
            fmu.slave.doStep(k * h, h)
            rows.append(fmu.get(*outputs))
        return np.array(rows)
    finally:
        fmu.close()


@pytest.mark.parametrize("start_values", [
    None,
    {"substeps": 3, "saturation_enabled": True, "theta2_0": 0.4, "dalpha1_0": -0.2, "m_payload": 0.1,
     "b_r1": 0.5, "b_l2": -0.3},
    {"lc2": 0.0, "J_link2": 0.0064, "Ks2": 6.9},   # paper-decoupled: link 2 balanced, h = 0
])
def test_native_plant_reproduces_python_plant(product, start_values):
    # same RK4 and the same float operations in the same order: equal to the last bit with
    # glibc's sin/cos on both sides (a different libm could move the last bits: tolerance 1e-12)
    rng = np.random.default_rng(6)
    t = np.arange(1500) * 1e-3
    torques = np.c_[4 * np.sin(5 * t) + rng.normal(0, 0.5, t.size), 2.5 * np.cos(7 * t)]
    python = _run(product["FTLMPlant"], torques, start_values)
    native = _run(product["FTLMPlantNative"], torques, start_values)
    assert np.all(np.isfinite(native)) and np.abs(python[:, 0]).max() > 0.1
    np.testing.assert_allclose(native, python, rtol=0, atol=1e-12)
    assert np.array_equal(native, python)   # measured: bit-identical


def test_native_plant_reports_bad_input_and_parameter(product):
    fmu = OpenedFMU(str(product["FTLMPlantNative"]))
    try:
        fmu.initialize()
        fmu.slave.setReal([fmu.vr["tau2"]], [float("nan")])
        with pytest.raises(FMICallException) as e:
            fmu.slave.doStep(0.0, 1e-3)
        assert e.value.status == 3   # fmi2Error
        assert "non-finite input tau2" in fmu.log_text()
    finally:
        fmu.close()
    fmu = OpenedFMU(str(product["FTLMPlantNative"]))
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        fmu.set("Ks2", -1.0)
        with pytest.raises(FMICallException) as e:
            fmu.slave.exitInitializationMode()
        assert e.value.status == 3
        assert "invalid parameter: Ks2 = -1: must be > 0" in fmu.log_text()
    finally:
        fmu.close()
    fmu = OpenedFMU(str(product["FTLMPlantNative"]))
    try:
        fmu.initialize()
        with pytest.raises(FMICallException):
            fmu.slave.setReal([fmu.vr["theta1"]], [1.0])
        assert "fmi2SetReal: theta1 is an output (outputs cannot be set): nothing set" in fmu.log_text()
    finally:
        fmu.close()


def test_rigid_arm_deadzone_and_motion(product):
    fmu = OpenedFMU(str(product["RigidArm2"]))
    try:
        fmu.initialize()
        vr = [fmu.vr["torque1"], fmu.vr["torque2"]]
        for k in range(100):   # inside the deadzone: nothing moves
            fmu.slave.setReal(vr, [0.9, -0.9])
            fmu.slave.doStep(k * 1e-3, 1e-3)
        assert fmu.get("q1", "q2", "qd1", "qd2") == [0.0, 0.0, 0.0, 0.0]
        for k in range(100, 600):
            fmu.slave.setReal(vr, [3.0, 0.0])
            fmu.slave.doStep(k * 1e-3, 1e-3)
        q1, q2, qd1, _ = fmu.get("q1", "q2", "qd1", "qd2")
        x, y = fmu.get("x_tip", "y_tip")
        assert q1 > 0.05 and qd1 > 0 and q2 < 0   # shoulder turns, the free elbow lags behind
        assert x ** 2 + y ** 2 < 0.65 ** 2 + 1e-12
    finally:
        fmu.close()


HOST = r"""
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    va_list ap; va_start(ap, m); vfprintf(stderr, m, ap); va_end(ap); fputc('\n', stderr);
}
#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) return 3;
int main(int argc, char **argv) {
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { printf("dlopen failed: %s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2False);
    if (!c) return 4;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 5;
    fmi2ValueReference in[2] = {0, 1}, out[1] = {2};
    fmi2Real tau[2] = {3.0, 2.0}, theta1 = 0.0;
    for (int k = 0; k < 500; k++) {
        fmi2SetReal(c, in, 2, tau);
        if (fmi2DoStep(c, k * 1e-3, 1e-3, fmi2True) != fmi2OK) return 6;
    }
    fmi2GetReal(c, out, 1, &theta1);
    printf("theta1 %.17g\n", theta1);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    return 0;
}
"""


@pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("cc") is None, reason="needs Linux and cc")
def test_a_host_without_python_loads_the_native_plant(product, tmp_path):
    import fmpy

    src = tmp_path / "host.c"
    src.write_text(HOST)
    exe = tmp_path / "host"
    subprocess.run(["cc", "-std=c99", "-I", str(Path(fmpy.__file__).parent / "c-code"), str(src), "-o", str(exe),
                    "-ldl"], check=True, capture_output=True)
    env = {"PATH": "/usr/bin:/bin"}   # no PYTHONHOME/PYTHONPATH, no LD_PRELOAD

    def host(model):
        d = tmp_path / model
        with zipfile.ZipFile(product[model]) as zf:
            zf.extractall(d)
            guid = zf.read("modelDescription.xml").decode().split('guid="')[1].split('"')[0]
        lib = d / "binaries" / fmpy.platform / f"{model}.so"
        return subprocess.run([str(exe), str(lib), guid, (d / "resources").as_uri()], capture_output=True,
                              text=True, env=env)

    native = host("FTLMPlantNative")
    assert native.returncode == 0, native.stdout + native.stderr
    theta1 = float(native.stdout.split()[1])
    python = _run(product["FTLMPlant"], [(3.0, 2.0)] * 500, outputs=("theta1",))[-1, 0]
    assert theta1 == python
    # the pythonfmu FMU cannot even be loaded there without LD_PRELOAD=libpython (docs/interop.md)
    pyfmu = host("FTLMPlant")
    assert pyfmu.returncode == 2 and "undefined symbol: _Py" in pyfmu.stdout
    assert "libpython" not in subprocess.run(["ldd", str(tmp_path / "FTLMPlantNative" / "binaries" / fmpy.platform
                                                         / "FTLMPlantNative.so")], capture_output=True,
                                             text=True).stdout
