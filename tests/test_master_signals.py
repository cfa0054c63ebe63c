"""Ctrl-C and SIGTERM while an FMU is inside doStep (docs/ssp.md, docs/reliability.md).

The compiled loop runs on a thread of its own; the main thread receives the signal, stops the
loop at its next step or, when an FMU never returns (a hostile native FMU that sleeps or spins
in doStep, or the native plant told to take 2e9 substeps), abandons it after a grace period:
exit 130 / 143 within a second or two, the rows so far readable as the partial result, no
temporary file, lock or extraction folder left. The signals come from the test (os.kill).
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

from ssp_fixtures import NSDECL, make_ssp

needs_cc = pytest.mark.skipif(not (sys.platform.startswith("linux") and shutil.which("cc")),
                              reason="the hostile FMU is built with cc on Linux")

# An FMI 2.0 co-simulation FMU whose output is y = t; from t >= at on, doStep sleeps (mode 1)
# or spins (mode 2) for an hour. Every FMI 2.0 function exists (fmpy resolves them all).
HOSTILE_C = r"""
#include <stdlib.h>
#include <string.h>
#include <time.h>
typedef struct { double t, mode, at; } hostile;
typedef void *fmi2Component;
typedef unsigned int vr_t;

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
int fmi2SetDebugLogging(void *c, int on, size_t n, const char *const *cats) { return 0; }
fmi2Component fmi2Instantiate(const char *name, int type, const char *guid, const char *res,
                              const void *functions, int visible, int logging) {
    hostile *h = calloc(1, sizeof *h);
    return h;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
int fmi2SetupExperiment(fmi2Component c, int tol_on, double tol, double t0, int stop_on, double stop) {
    ((hostile *)c)->t = t0;
    return 0;
}
int fmi2EnterInitializationMode(fmi2Component c) { return 0; }
int fmi2ExitInitializationMode(fmi2Component c) { return 0; }
int fmi2Terminate(fmi2Component c) { return 0; }
int fmi2Reset(fmi2Component c) { return 0; }
int fmi2GetReal(fmi2Component c, const vr_t *vr, size_t n, double *v) {
    hostile *h = c;
    for (size_t i = 0; i < n; i++)
        v[i] = vr[i] == 0 ? h->t : vr[i] == 1 ? h->mode : h->at;
    return 0;
}
int fmi2SetReal(fmi2Component c, const vr_t *vr, size_t n, const double *v) {
    hostile *h = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) h->mode = v[i];
        else if (vr[i] == 2) h->at = v[i];
        else return 3;
    }
    return 0;
}
int fmi2DoStep(fmi2Component c, double t, double dt, int no_prior) {
    hostile *h = c;
    if (h->mode != 0 && t >= h->at) {
        time_t end = time(NULL) + 3600;
        if (h->mode == 1) {
            struct timespec second = {1, 0};
            while (time(NULL) < end)
                nanosleep(&second, NULL);
        } else {
            volatile unsigned long spin = 0;
            while (time(NULL) < end)
                spin++;
        }
    }
    h->t = t + dt;
    return 0;
}
#define STUB(name) int name(void) { return 3; }
STUB(fmi2GetInteger) STUB(fmi2GetBoolean) STUB(fmi2GetString) STUB(fmi2SetInteger) STUB(fmi2SetBoolean)
STUB(fmi2SetString) STUB(fmi2GetFMUstate) STUB(fmi2SetFMUstate) STUB(fmi2FreeFMUstate)
STUB(fmi2SerializedFMUstateSize) STUB(fmi2SerializeFMUstate) STUB(fmi2DeSerializeFMUstate)
STUB(fmi2GetDirectionalDerivative) STUB(fmi2SetRealInputDerivatives) STUB(fmi2GetRealOutputDerivatives)
STUB(fmi2CancelStep) STUB(fmi2GetStatus) STUB(fmi2GetRealStatus) STUB(fmi2GetIntegerStatus)
STUB(fmi2GetBooleanStatus) STUB(fmi2GetStringStatus)
"""

HOSTILE_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Hostile" guid="{hostile-0001}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Hostile" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="s"><BaseUnit s="1"/></Unit><Unit name="1"/></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="1" causality="parameter" variability="tunable">
      <Real unit="1" start="0"/></ScalarVariable>
    <ScalarVariable name="at" valueReference="2" causality="parameter" variability="tunable">
      <Real unit="s" start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def hostile_ssp(tmp_path_factory):
    if not (sys.platform.startswith("linux") and shutil.which("cc")):
        pytest.skip("the hostile FMU is built with cc on Linux")
    folder = tmp_path_factory.mktemp("hostile")
    source = folder / "hostile.c"
    source.write_text(HOSTILE_C)
    library = folder / "Hostile.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-O1", "-o", str(library), str(source)], check=True)
    fmu = folder / "Hostile.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.writestr("modelDescription.xml", HOSTILE_MD)
        zf.write(library, "binaries/linux64/Hostile.so")
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {NSDECL} name="hostile" version="1.0">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="hostile" source="resources/Hostile.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="s"/></ssd:Connector>
          <ssd:Connector name="mode" kind="parameter"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="at" kind="parameter"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="10"/>
</ssd:SystemStructureDescription>
"""
    return make_ssp(folder / "hostile.ssp", ssd, {"resources/Hostile.fmu": fmu})


def _start(tmp_path, ssp, output, *options):
    private_tmp = tmp_path / "tmp"
    private_tmp.mkdir()
    results = tmp_path / "results"
    results.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "ftlm.cli", "run", str(ssp), "--output", str(results / output),
                             "--quiet", *options], stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(private_tmp)})
    return proc, results, private_tmp


def _wait_until_inside_do_step(proc, results, settle=1.0):
    """Until the run has rows on disk, then ``settle`` s more (the FMU is in its long doStep)."""
    deadline = time.monotonic() + 60
    while not list(results.glob(".*.tmp.*")):
        if proc.poll() is not None:
            pytest.fail(f"ftlm run ended early: {proc.stderr.read()}")
        if time.monotonic() > deadline:
            pytest.fail("no temporary result file within 60 s")
        time.sleep(0.05)
    time.sleep(settle)
    assert proc.poll() is None, proc.stderr.read()


def _signal_and_time(proc, signals):
    started = time.monotonic()
    for signum in signals:
        os.kill(proc.pid, signum)
        time.sleep(0.05)
    try:
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    return time.monotonic() - started, err


@needs_cc
@pytest.mark.parametrize("mode, signals, code, message", [
    (1, [signal.SIGINT], 130, "ftlm: error: interrupted"),
    (2, [signal.SIGINT], 130, "ftlm: error: interrupted"),
    (1, [signal.SIGTERM], 143, "ftlm: error: terminated (SIGTERM)"),
    (2, [signal.SIGTERM], 143, "ftlm: error: terminated (SIGTERM)"),
    (2, [signal.SIGINT, signal.SIGINT], 130, "ftlm: error: interrupted"),
], ids=["sleep-int", "spin-int", "sleep-term", "spin-term", "spin-int-int"])
def test_signal_while_a_native_fmu_hangs_in_do_step(tmp_path, hostile_ssp, mode, signals, code, message):
    """The FMU never returns from doStep at t = 0.5: the run still ends within 2 s (load
    included) with the signal's exit code, one line, the 501 rows up to t = 0.5 readable."""
    proc, results, private_tmp = _start(tmp_path, hostile_ssp, "r.csv", "--step-size", "0.001",
                                        "--set", f"hostile.mode={mode}", "--set", "hostile.at=0.5")
    _wait_until_inside_do_step(proc, results)
    elapsed, err = _signal_and_time(proc, signals)
    assert proc.returncode == code, err
    assert err.strip().splitlines() == [message]
    assert elapsed < 2.0, f"{elapsed:.2f} s from the signal to the exit"
    data = read_csv(results / "r.ftlm-partial.csv")
    assert len(data) == 501 and data["time"][-1] == 0.5
    assert np.allclose(np.diff(data["time"]), 0.001) and np.array_equal(data["hostile.y"], data["time"])
    assert sorted(p.name for p in results.iterdir()) == ["r.ftlm-partial.csv"]   # no temporary file, no lock
    assert list(private_tmp.iterdir()) == []                                # no extraction folder


@needs_cc
def test_parquet_partial_of_an_abandoned_run_is_readable(tmp_path, hostile_ssp):
    pq = pytest.importorskip("pyarrow.parquet")
    proc, results, private_tmp = _start(tmp_path, hostile_ssp, "r.parquet", "--step-size", "0.001",
                                        "--set", "hostile.mode=1", "--set", "hostile.at=0.5")
    _wait_until_inside_do_step(proc, results)
    elapsed, err = _signal_and_time(proc, [signal.SIGTERM])
    assert proc.returncode == 143 and elapsed < 2.0, (elapsed, err)
    table = pq.read_table(results / "r.ftlm-partial.parquet")
    assert table.num_rows == 501 and table.column("time").to_numpy()[-1] == 0.5
    assert sorted(p.name for p in results.iterdir()) == ["r.ftlm-partial.parquet"]
    assert list(private_tmp.iterdir()) == []


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_inside_the_native_plants_2e9_substeps(tmp_path, built_products, signum, code):
    """`--set plant.substeps=2000000000`: the first doStep takes minutes. Ctrl-C or SIGTERM
    ends the run within 2 s; the partial holds the row at t = 0."""
    proc, results, private_tmp = _start(tmp_path, built_products["FTLM_native"], "n.csv",
                                        "--set", "plant.substeps=2000000000")
    _wait_until_inside_do_step(proc, results)
    elapsed, err = _signal_and_time(proc, [signum])
    assert proc.returncode == code, err
    assert elapsed < 2.0, f"{elapsed:.2f} s from the signal to the exit"
    data = read_csv(results / "n.ftlm-partial.csv")
    assert len(data) == 1 and data["time"][0] == 0.0
    assert sorted(p.name for p in results.iterdir()) == ["n.ftlm-partial.csv"]
    assert list(private_tmp.iterdir()) == []
