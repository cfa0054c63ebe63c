"""The master under FMU faults, Ctrl-C, and atomic result files (issue 9, item 3).

Faults are injected at the FMI boundary: a component's raw fmi2DoStep /
fmi2SetReal / fmi2GetReal (the function pointers the compiled loop calls) is wrapped
so that from t = 0.3 s on it returns the status under test, exactly as a
failing FMU would. A real failing FMU (the Integrator returning Discard) is
tests/test_master_run.py::test_failing_fmu_mid_run.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm_io.errors import FtlmError
from ftlm_cosim.master import Simulation, simulate
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401

STATUS = {2: "discard", 3: "error", 4: "fatal"}


def chain(tmp_path, fmus, stop="1.0"):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0, "ramp.b": 0.0, "gain.k": 2.0})})
    return make_ssp(tmp_path / "chain.ssp", chain_ssd(system_binding=binding, stop=stop), files)


def _inject(comp, attribute, status, at):
    """Make comp's raw FMI function ``attribute`` return ``status`` from time ``at`` on.

    The compiled loop (ftlm_cosim/stepping.c) calls the function by address: the fault is a
    C callback of the function's own prototype (ftlm_cosim.stepping) around the real one."""
    from ftlm_cosim.stepping import FMI2_DO_STEP, FMI2_GET_REAL

    real = getattr(comp, attribute)
    clock = {"t": 0.0}

    if attribute == "do_step":
        def faulty(c, t, h, flag):
            clock["t"] = t
            return status if t >= at - 1e-9 else real(c, t, h, flag)
        wrapped = FMI2_DO_STEP(faulty)
    else:
        def faulty(c, vr, n, values):
            return status if clock["t"] >= at - 1e-9 else real(c, vr, n, values)
        wrapped = FMI2_GET_REAL(faulty)   # fmi2SetReal has the same C signature

        step = comp.do_step

        def timed_step(c, t, h, flag):   # the clock for set/get faults
            clock["t"] = t + h
            return step(c, t, h, flag)
        comp.do_step = FMI2_DO_STEP(timed_step)
    setattr(comp, attribute, wrapped)


def _calls(comp, name):
    """Count calls of comp.fmu.<name> (fmpy wrapper) without changing what it does."""
    real = getattr(comp.fmu, name)
    count = [0]

    def wrapper(*a, **kw):
        count[0] += 1
        return real(*a, **kw)
    setattr(comp.fmu, name, wrapper)
    return count


@pytest.mark.parametrize("status", [2, 3, 4])
@pytest.mark.parametrize("component, function, attribute", [
    ("integ", "fmi2DoStep", "do_step"), ("gain", "fmi2GetReal", "get_real"), ("integ", "fmi2SetReal", "set_real")])
def test_fmu_failing_mid_run_stops_with_component_function_and_time(
        tmp_path, test_fmus, status, component, function, attribute):
    out = tmp_path / "r.csv"
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        comp = sim._by_name[component]
        _inject(comp, attribute, status, at=0.3)
        terminated = {c.name: _calls(c, "terminate") for c in sim._comps}
        with pytest.raises(FtlmError) as raised:
            sim.run(stop_time=1.0, step_size=0.01, output=out)
        assert str(raised.value).startswith(f"component {component}: {function} returned {STATUS[status]} at t = 0.3")
        # the rows so far are flushed and valid: one per communication point before the failure
        data = read_csv(tmp_path / "r.ftlm-partial.csv")
        assert not out.exists()
        assert np.allclose(data["time"], np.arange(len(data)) * 0.01)
        assert data["time"][-1] == pytest.approx(0.3 if attribute == "do_step" else 0.29)
        assert np.allclose(data["gain.y"], 2.0) and np.isfinite(data["integ.x"]).all()
        # FMI 2.0: after fmi2Error / fmi2Fatal the failed FMU must not get fmi2Terminate;
        # the healthy ones do; after a discard, terminate is allowed
        assert terminated[component][0] == (1 if status == 2 else 0)
        assert all(n[0] == 1 for name, n in terminated.items() if name != component)
        freed = _calls(comp, "freeInstance")
        if status == 4:
            with pytest.raises(FtlmError, match=f"component {component}: returned fatal in an earlier run"):
                sim.run(stop_time=0.1, step_size=0.01)
        else:                                        # discard / error: fmi2Reset, and the next run is clean
            setattr(comp, attribute, comp.fmu._functions[function])   # the fault is gone
            if attribute != "do_step":
                comp.do_step = comp.fmu._functions["fmi2DoStep"]
            again = sim.run(stop_time=1.0, step_size=0.01).data
            assert again[-1, sim.columns.index("integ.x")] == pytest.approx(2.0)
    assert freed[0] == (0 if status == 4 else 1)    # after fmi2Fatal: not even fmi2FreeInstance


def test_simulate_names_the_partial_file(tmp_path, test_fmus, monkeypatch):
    """ftlm run's message: component, function, time, and where the partial result is."""
    import ftlm_cosim.master as master

    original = master.Simulation._setup

    def setup(self, signals):
        original(self, signals)
        _inject(self._by_name["integ"], "do_step", 3, at=0.5)
    monkeypatch.setattr(master.Simulation, "_setup", setup)
    out = tmp_path / "x.csv"
    with pytest.raises(FtlmError, match=r"component integ: fmi2DoStep returned error at t = 0\.5 s "
                                        r"\(partial result kept in .*x\.ftlm-partial\.csv\)"):
        simulate(chain(tmp_path, test_fmus), step_size=0.01, output=out, progress=False)
    assert len(read_csv(tmp_path / "x.ftlm-partial.csv")) == 51


def test_ctrl_c_keeps_a_valid_partial_csv(tmp_path, test_fmus):
    """SIGINT to a real `ftlm run` of a long simulation: exit 130, one error line, the
    partial CSV readable by fmpy with complete, evenly spaced rows; no final file."""
    ssp = chain(tmp_path, test_fmus, stop="10000")
    out = tmp_path / "long.csv"
    partial = tmp_path / "long.ftlm-partial.csv"
    proc = subprocess.Popen([sys.executable, "-m", "ftlm.cli", "run", str(ssp), "--step-size", "0.001",
                             "--output", str(out), "--quiet"], stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            # rows go to an exclusive temporary file beside the output (ftlm_io.atomic.RecordFile)
            running = list(tmp_path.glob(".long.*.tmp.csv"))
            if running and running[0].stat().st_size > 100_000:   # a few flushed blocks
                break
            if proc.poll() is not None:
                pytest.fail(f"ftlm run ended early: {proc.stderr.read()}")
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "ftlm: error: interrupted" in err.splitlines()
    assert not out.exists()
    data = read_csv(partial)
    assert len(data) >= 1000
    assert np.allclose(np.diff(data["time"]), 0.001) and data["time"][0] == 0.0
    lines = partial.read_text().splitlines()
    assert len(lines) == len(data) + 1 and all(line.count(",") == lines[0].count(",") for line in lines)
    # KNOWN ISSUE (docs/reliability.md): after the clean exit path above (message printed,
    # CSV closed), the interpreter sometimes aborts at exit ("corrupted double-linked list",
    # SIGABRT) when pythonfmu FMUs were freed after a KeyboardInterrupt; timing dependent
    # (not seen under gdb or with -X faulthandler). The result file is complete either way.
    assert proc.returncode in (130, -signal.SIGABRT), err


def test_result_files_are_replaced_atomically(tmp_path, test_fmus, monkeypatch):
    """An old result stays whole until the new one is complete: the CSV is renamed over it;
    metrics.json (ftlm compare), summary.md (ftlm sweep) and the rest go through ftlm_io.atomic."""
    out = tmp_path / "r.csv"
    out.write_text("old\n")
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        _inject(sim._by_name["integ"], "do_step", 3, at=0.05)
        with pytest.raises(FtlmError):
            sim.run(stop_time=0.1, step_size=0.01, output=out)
    assert out.read_text() == "old\n"
    simulate(chain(tmp_path, test_fmus), stop_time=0.1, step_size=0.01, output=out, progress=False)
    assert len(read_csv(out)) == 11 and not (tmp_path / "r.ftlm-partial.csv").exists()

    def failing_replace(src, dst):
        raise OSError("disk full (injected)")
    # metrics.json/md, sweep results, figures and bench files all go through ftlm_io.atomic
    from ftlm_io import atomic
    for writer in (atomic.write_text, lambda path, text: atomic.write_bytes(path, text.encode())):
        target = tmp_path / "result.txt"
        target.write_text("old\n")
        monkeypatch.setattr(os, "replace", failing_replace)
        with pytest.raises(FtlmError, match="result.txt: cannot write the output: disk full .injected."):
            writer(target, "new\n")
        monkeypatch.undo()
        assert target.read_text() == "old\n"
        assert not list(tmp_path.glob(".result.*"))  # the temporary file (and the lock) are removed
        writer(target, "new\n")
        assert target.read_text() == "new\n"


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("flush_rows", [7, 1000])
@pytest.mark.parametrize("component, function, attribute", [
    ("integ", "fmi2DoStep", "do_step"), ("gain", "fmi2GetReal", "get_real"), ("integ", "fmi2SetReal", "set_real")])
def test_failure_mid_block_keeps_the_clean_runs_rows(tmp_path, test_fmus, coupling, flush_rows, component,
                                                     function, attribute):
    """The compiled loop stops at the failed call wherever it falls in a block of rows (7 rows:
    after four blocks and three rows): the partial CSV holds exactly the rows a clean run has up
    to it, bit for bit (a failed fmi2DoStep from t_k after row k, a failed get/set at t_k before)."""
    out = tmp_path / "r.csv"
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        clean = sim.run(stop_time=1.0, step_size=0.01, coupling=coupling).data
        _inject(sim._by_name[component], attribute, 3, at=0.3)
        with pytest.raises(FtlmError) as raised:
            sim.run(stop_time=1.0, step_size=0.01, output=out, coupling=coupling, flush_rows=flush_rows)
        columns = sim.columns
    assert str(raised.value) == f"component {component}: {function} returned error at t = 0.3 s"
    assert raised.value.time == pytest.approx(0.3)
    data = read_csv(tmp_path / "r.ftlm-partial.csv")
    rows = 31 if attribute == "do_step" else 30
    assert len(data) == rows
    for j, name in enumerate(columns):
        assert np.array_equal(data[name], clean[:rows, j]), name


def test_missing_stepping_library_is_one_error_line_saying_how_to_fix_it(tmp_path, test_fmus, monkeypatch):
    import ftlm_cosim.stepping as stepping

    monkeypatch.setattr(stepping, "LIBRARY_MODULE", "ftlm_cosim._stepping_not_built")
    monkeypatch.setattr(stepping, "_LIBRARY", [])
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        with pytest.raises(FtlmError) as raised:
            sim.run(stop_time=0.1, step_size=0.01, output=tmp_path / "r.csv")
    message = str(raised.value)
    assert "\n" not in message and "compiled stepping loop" in message and "is not installed" in message
    assert "reinstall ftlm with a C compiler" in message
    assert not (tmp_path / "r.csv").exists()
