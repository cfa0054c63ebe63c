"""Our FMUs called directly with bad arguments (docs/reliability.md, section 6.6).

pythonfmu 0.7.0 returns fmi2Fatal for any exception that leaves the Python slave,
and its error path then releases Python objects once too often: after
fmi2FreeInstance, new instances plus a garbage collection crashed the host
(SIGSEGV). Every entry point of fmu_src/adapter_core.py is guarded now: a bad call
returns OK (doStep: Discard), changes nothing and logs an Error naming the problem
(pythonfmu has no path to fmi2Error). The crash cases run in a subprocess, which
must exit 0. The native C plant returns fmi2Error. pythonfmu3 0.3.4 (our FMI 3.0
FMUs) has the same error path: the sticky-fatal test runs for it too.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmu_tools import OpenedFMU
from ftlm_cosim import fmu_log

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
DT = 1e-3
ERROR = 3
MODELS = ["FTLMPlant", "FixedTimeController", "PSFController", "Reference"]


def _errors(fmu):
    return [text for status, text in fmu.messages if status >= ERROR]


def _run_script(code: str, *args) -> dict:
    """Run ``code`` in a fresh interpreter (a host crash must not take the test run down)."""
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=ROOT, env={**os.environ, "PYTHONPATH": f"{ROOT}:{TESTS}"})
    assert proc.returncode == 0, f"host process ended with {proc.returncode}:\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


BAD_CALLS = """
    import gc, json, sys
    from fmu_tools import OpenedFMU
    from fmpy import extract
    from fmpy.fmi1 import FMICallException

    paths = dict(arg.split("=", 1) for arg in sys.argv[1:])
    dirs = {m: extract(p) for m, p in paths.items()}
    report = {}

    def call(fmu, label, f):
        before = len(fmu.messages)
        try:
            value = f()
            status = "ok"
        except FMICallException as e:
            value, status = None, {2: "discard", 3: "error", 4: "fatal"}.get(e.status, e.status)
        errors = [t for s, t in fmu.messages[before:] if s >= 3]
        plain = isinstance(value, list) and all(isinstance(x, (int, float)) for x in value)
        report[f"{fmu.model}: {label}"] = {"status": status, "errors": errors,
                                         "value": value if plain else repr(value)}
        return value

    models = list(paths)
    other = {m: models[(i + 1) % len(models)] for i, m in enumerate(models)}
    opened = {}
    for m in models:
        fmu = OpenedFMU(paths[m], instance_name=m, unzip_dir=dirs[m])
        fmu.model = m
        fmu.initialize()
        opened[m] = fmu
    for m, fmu in opened.items():
        variables = fmu.description.modelVariables
        real = next(v.valueReference for v in variables if v.type == "Real" and v.causality == "input"
                    ) if any(v.causality == "input" for v in variables) else variables[0].valueReference
        output = next(v.valueReference for v in variables if v.causality == "output" and v.type == "Real")
        integer = next((v.valueReference for v in variables if v.type == "Integer"), None)
        call(fmu, "setInteger unknown vr", lambda: fmu.slave.setInteger([9999], [1]))
        call(fmu, "setInteger on a Real", lambda: fmu.slave.setInteger([real], [1]))
        call(fmu, "getInteger on a Real", lambda: fmu.slave.getInteger([real]))
        call(fmu, "getInteger unknown vr", lambda: fmu.slave.getInteger([9999]))
        call(fmu, "getBoolean unknown vr", lambda: fmu.slave.getBoolean([9999]))
        call(fmu, "getBoolean on a Real", lambda: fmu.slave.getBoolean([real]))
        call(fmu, "setBoolean on a Real", lambda: fmu.slave.setBoolean([real], [True]))
        if integer is not None:
            call(fmu, "getReal on an Integer", lambda: fmu.slave.getReal([integer]))
        call(fmu, "setReal on an output", lambda: fmu.slave.setReal([output], [1.0]))
        call(fmu, "getString", lambda: fmu.slave.getString([0]))
        call(fmu, "setString", lambda: fmu.slave.setString([0], ["x"]))
        foreign = opened[other[m]].slave.getFMUstate()
        call(fmu, "setFMUstate with another FMU's state", lambda: fmu.slave.setFMUstate(foreign))
        opened[other[m]].slave.freeFMUstate(foreign)
        state = fmu.slave.getFMUstate()
        serial = call(fmu, "serializeFMUstate", lambda: fmu.slave.serializeFMUstate(state))
        back = call(fmu, "deSerializeFMUstate", lambda: fmu.slave.deSerializeFMUstate(b"", None))
        if back is not None:
            call(fmu, "setFMUstate with a deserialized state", lambda: fmu.slave.setFMUstate(back))
            fmu.slave.freeFMUstate(back)
        fmu.slave.freeFMUstate(state)
        call(fmu, "doStep after all that", lambda: fmu.slave.doStep(0.0, 1e-3))
    for fmu in opened.values():
        fmu.close()
    del opened, fmu
    gc.collect()
    for round in range(3):                 # new instances after the frees, and garbage collections
        for m in models:
            fmu = OpenedFMU(paths[m], instance_name=f"{m}{round}", unzip_dir=dirs[m])
            fmu.model = m
            fmu.initialize()
            call(fmu, f"new instance {round} doStep", lambda: fmu.slave.doStep(0.0, 1e-3))
            fmu.close()
            gc.collect()
    print(json.dumps(report))
"""


def test_bad_calls_are_refused_without_fatal_and_the_host_survives(built_products):
    """Unknown value references, calls of the wrong type, setFMUstate with another FMU's
    state, String calls, serialization: each OK (pythonfmu cannot return fmi2Error) with an
    Error log line and no effect; afterwards free, new instances, gc: no crash."""
    report = _run_script(BAD_CALLS, *(f"{m}={built_products[m]}" for m in MODELS))
    bad = {label: r for label, r in report.items() if "doStep" not in label}
    assert len(bad) >= 4 * 13
    for label, r in bad.items():
        assert r["status"] == "ok", (label, r)
        # fmi2DeSerializeFMUstate: pythonfmu calls it on the class, there is no instance to
        # log to; the state it returns is refused (with a log line) by fmi2SetFMUstate
        assert r["errors"] or label.endswith(": deSerializeFMUstate"), f"{label}: no Error log line"
    for label, r in report.items():
        if "doStep" in label:
            assert r["status"] == "ok" and not r["errors"], (label, r)
    plant = {label.split(": ", 1)[1]: r for label, r in report.items() if label.startswith("FTLMPlant: ")}
    assert "unknown value reference 9999" in plant["setInteger unknown vr"]["errors"][0]
    assert "tau1 (value reference 0) is Real, not Integer" in plant["getInteger on a Real"]["errors"][0]
    assert plant["getInteger on a Real"]["value"] == [0]
    assert "is an output (outputs cannot be set)" in plant["setReal on an output"]["errors"][0]
    assert "not a state of FTLMPlant (it is from FixedTimeController)" in \
        plant["setFMUstate with another FMU's state"]["errors"][0]
    assert "not supported" in plant["serializeFMUstate"]["errors"][0] and plant["serializeFMUstate"]["value"] == "b''"
    assert "not a state of FTLMPlant" in plant["setFMUstate with a deserialized state"]["errors"][0]


INTERRUPTER = '''
import fmi2_adapter
from adapter_core import Variable

fmi2_adapter.keep_entry_globals(globals())


class Interrupter(fmi2_adapter.Fmi2Adapter):
    """y = k u after each step; an input above 0.5 makes doStep raise KeyboardInterrupt,
    as a second Ctrl-C in a Python host does while the FMU's code runs."""

    interface = (Variable("u", "input", "1", "input"), Variable("y", "output", "1", "output"),
                 Variable("k", "parameter", "1", "gain", 1.0))

    def configure(self, parameters):
        self.k = parameters["k"]

    def compute_outputs(self):
        self.set_output("y", self.k * self.value("u"))

    def advance(self, time, step_size):
        if self.value("u") > 0.5:
            raise KeyboardInterrupt
        return None

    def package_state(self):
        return None

    def restore_package_state(self, state):
        pass
'''

STICKY = """
    import gc, json, sys
    from fmu_tools import OpenedFMU
    from fmpy.fmi1 import FMICallException

    path = sys.argv[1]
    report = []

    def status(f):
        try:
            f()
            return "ok"
        except FMICallException as e:
            return {2: "discard", 3: "error", 4: "fatal"}.get(e.status, e.status)

    fmu = OpenedFMU(path)
    fmu.initialize()
    vr = [fmu.vr["u"]], [fmu.vr["y"]]
    report.append(status(lambda: fmu.slave.doStep(0.0, 1e-3)))
    fmu.slave.setReal(vr[0], [1.0])
    report.append(status(lambda: fmu.slave.doStep(1e-3, 1e-3)))     # KeyboardInterrupt inside: fatal
    report.append(status(lambda: fmu.slave.doStep(1e-3, 1e-3)))     # sticky from here on
    report.append(status(lambda: fmu.slave.setReal(vr[0], [0.0])))
    report.append(status(lambda: fmu.slave.getReal(vr[1])))
    report.append(status(lambda: fmu.slave.getFMUstate()))
    report.append(status(lambda: fmu.slave.doStep(1e-3, 1e-3)))
    fatal_lines = [t for s, t in fmu.messages if s == 4]
    fmu.slave.freeInstance()
    gc.collect()
    for k in range(3):                                              # the host goes on
        other = OpenedFMU(path, instance_name=f"again{k}")
        other.initialize()
        report.append(status(lambda: other.slave.doStep(0.0, 1e-3)))
        other.close()
        gc.collect()
    print(json.dumps({"statuses": report, "fatal": fatal_lines}))
"""


def test_fatal_is_sticky_and_does_not_crash_the_host(tmp_path):
    """Where pythonfmu still produces fmi2Fatal (a BaseException inside the FMU), every later
    call returns fatal, never OK; freeing it and making new instances does not crash."""
    from pythonfmu.builder import FmuBuilder

    script = tmp_path / "Interrupter.py"
    script.write_text(INTERRUPTER)
    fmu = FmuBuilder.build_FMU(script, dest=tmp_path, project_files=[
        ROOT / "fmu_src" / name for name in ("adapter_core.py", "fmi2_adapter.py", "pythonfmu_exit_guard.py")])
    result = _run_script(STICKY, fmu)
    assert result["statuses"] == ["ok", "fatal", "fatal", "fatal", "fatal", "fatal", "fatal", "ok", "ok", "ok"]
    assert any("refused" in line and "fmi2Fatal" in line for line in result["fatal"])


def test_fatal_is_sticky_and_does_not_crash_the_host_with_pythonfmu3(tmp_path):
    """The same for an FMI 3.0 FMU: pythonfmu3 0.3.4 releases the same three objects on its
    error path; the adapter keeps them, and the host survives freeing and new instances."""
    from pythonfmu3.builder import FmuBuilder

    script = tmp_path / "Interrupter3.py"
    script.write_text(INTERRUPTER.replace("import fmi2_adapter", "import fmi3_adapter\nfrom pythonfmu3 import Fmi3Slave")
                      .replace("fmi2_adapter.keep_entry_globals(globals())\n", "")
                      .replace("class Interrupter(fmi2_adapter.Fmi2Adapter):",
                               "class Interrupter(fmi3_adapter.Fmi3Adapter, Fmi3Slave):"))
    fmu = FmuBuilder.build_FMU(script, dest=tmp_path / "fmi3", project_files=[
        ROOT / "fmu_src" / name for name in ("adapter_core.py", "fmi3_adapter.py", "fmi3_description.py",
                                             "pythonfmu_exit_guard.py")])
    sticky3 = (STICKY.replace("OpenedFMU(", "OpenedFMU3(").replace("import OpenedFMU", "import OpenedFMU3")
               .replace("setReal(", "setFloat64(").replace("getReal(", "getFloat64(").replace("getFMUstate(", "getFMUState("))
    result = _run_script(sticky3, fmu)
    assert result["statuses"] == ["ok", "fatal", "fatal", "fatal", "fatal", "fatal", "fatal", "ok", "ok", "ok"]
    assert any("refused" in line and "fmi3Fatal" in line for line in result["fatal"])


@pytest.fixture(scope="module")
def plant(built_fmu):
    path = built_fmu("FTLMPlant")
    return path, extract(path)


def test_fixed_parameter_refuses_writes_after_initialization(plant):
    fmu = OpenedFMU(plant[0], unzip_dir=plant[1])
    try:
        fmu.initialize({"Ks1": 2.0})
        fmu.slave.setReal([fmu.vr["Ks1"]], [99.0])
        assert "Ks1 is a parameter with variability fixed: it can only be set before " \
               "fmi2ExitInitializationMode" in _errors(fmu)[-1]
        fmu.slave.setBoolean([fmu.vr["saturation_enabled"]], [True])
        assert "saturation_enabled is a parameter with variability fixed" in _errors(fmu)[-1]
        fmu.slave.setInteger([fmu.vr["substeps"]], [7])
        assert "substeps is a parameter with variability fixed" in _errors(fmu)[-1]
        assert fmu.get("Ks1") == [2.0] and fmu.slave.getInteger([fmu.vr["substeps"]]) != [7]
        fmu.set("tau1", 1.5)                                # inputs stay settable
        fmu.slave.doStep(0.0, DT)
        assert fmu.get("tau1") == [1.5] and len(_errors(fmu)) == 3
    finally:
        fmu.close()


@pytest.mark.parametrize("first, second", [(0.5, None), (0.0, 0.0), (0.0, -DT), (0.0, math.nan), (0.0, 2 * DT)])
def test_do_step_must_continue_the_instances_time(plant, first, second):
    """A currentCommunicationPoint that does not match the instance's time used to be
    accepted silently: refused (Discard) with a log line naming both times."""
    fmu = OpenedFMU(plant[0], unzip_dir=plant[1])
    try:
        fmu.initialize()
        fmu.set("tau1", 2.0)
        if second is None:                                   # the first step must start at the start time
            with pytest.raises(FMICallException) as raised:
                fmu.slave.doStep(first, DT)
            wrong, at = first, 0.0
        else:
            fmu.slave.doStep(first, DT)
            with pytest.raises(FMICallException) as raised:
                fmu.slave.doStep(second, DT)
            wrong, at = second, DT
        assert raised.value.status == 2
        assert f"doStep at t = {wrong!r}: the instance is at t = {at!r}" in _errors(fmu)[-1]
        fmu.slave.doStep(at, DT)                             # the right point still works
        fmu.slave.doStep(at + DT, DT)                        # t0 + k h rounding is accepted
    finally:
        fmu.close()


def test_native_plant_refuses_a_non_continuing_communication_point(built_products):
    fmu = OpenedFMU(built_products["FTLMPlantNative"])
    try:
        fmu.initialize(start_time=1.0)
        with pytest.raises(FMICallException) as raised:
            fmu.slave.doStep(0.0, DT)
        assert raised.value.status == ERROR
        assert "communication point t = 0 does not continue the instance's time t = 1" in _errors(fmu)[-1]
    finally:
        fmu.slave.freeInstance()
        fmu_log.release(fmu._log_key)
    fmu = OpenedFMU(built_products["FTLMPlantNative"])
    try:
        fmu.initialize(start_time=1.0)
        for k in range(3):
            fmu.slave.doStep(1.0 + k * DT, DT)               # continuing (t0 + k h): fine
        assert not _errors(fmu)
    finally:
        fmu.close()


def test_guid_is_checked_where_pythonfmu_lets_us(built_products, plant):
    """The native plant refuses a wrong GUID. pythonfmu 0.7.0's fmi2Instantiate does not
    hand the GUID to the Python slave, so the pythonfmu FMUs cannot check it (documented
    in docs/reliability.md): a wrong GUID instantiates."""
    def instantiate(path, unzip_dir, model):
        messages = []
        callbacks, key = fmu_log.callbacks(lambda status, text: messages.append(text))
        slave = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzip_dir,
                          modelIdentifier=model, instanceName="wrong-guid")
        try:
            slave.instantiate(callbacks=callbacks, loggingOn=True)
            slave.freeInstance()
            return True, messages
        except Exception:
            return False, messages
        finally:
            fmu_log.release(key)

    ok, messages = instantiate(built_products["FTLMPlantNative"], extract(built_products["FTLMPlantNative"]),
                               "FTLMPlantNative")
    assert not ok and any("does not match this FMU's GUID" in m for m in messages)
    ok, _ = instantiate(plant[0], plant[1], "FTLMPlant")
    assert ok   # pythonfmu: not checkable
