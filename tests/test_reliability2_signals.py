"""Reliability II, item 5: signals, leftovers and resource limits (issue 16; docs/reliability.md).

SIGTERM is handled like Ctrl-C (partial CSV completed, extraction folder removed,
exit 143 with one line); a sweep's workers die with it (TERM or KILL) and every
extraction folder goes, even a killed worker's; a sweep refuses a grid over
ftlm_batch.spec.MAX_RUNS before expanding it, and starts no more workers than runs.
Temporary folders are pointed at an empty folder (TMPDIR, tempfile.tempdir) that
must be empty afterwards.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm_batch import sweep as sweep_module
from ftlm_batch.spec import MAX_RUNS, load_spec
from ftlm_batch.sweep import read_rows, run_sweep
from ftlm_io.errors import FtlmError
from ssp_fixtures import add_component, build_fault_fmu, chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401

CRASH_CONNECTORS = ('<ssd:Connector name="mode" kind="parameter"><ssc:Real/></ssd:Connector>'
                    '<ssd:Connector name="at" kind="parameter"><ssc:Real/></ssd:Connector>')


def _wait_for(predicate, timeout=60.0, proc=None, what="condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"process ended early waiting for {what}: {proc.stderr.read() if proc.stderr else ''}")
        time.sleep(0.05)
    pytest.fail(f"timed out waiting for {what}")


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _env(tmp):
    return {**os.environ, "TMPDIR": str(tmp)}


@pytest.fixture()
def private_tmp(tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    return tmp


# -- ftlm run ---------------------------------------------------------------------------------
def test_sigterm_to_ftlm_run_completes_the_partial_csv_and_cleans_up(tmp_path, private_tmp, test_fmus):
    """SIGTERM used to leave the 5 MB extraction folder and say nothing. Now: one line,
    exit 143, the partial CSV readable with complete rows, the extraction folder removed."""
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(test_fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0, "ramp.b": 0.0, "gain.k": 2.0})})
    ssp = make_ssp(tmp_path / "chain.ssp", chain_ssd(system_binding=binding, stop="10000"), files)
    out = tmp_path / "long.csv"
    proc = subprocess.Popen([sys.executable, "-m", "ftlm.cli", "run", str(ssp), "--step-size", "0.001",
                             "--output", str(out), "--quiet"], stderr=subprocess.PIPE, text=True, env=_env(private_tmp))
    try:
        def running():
            temporary = list(tmp_path.glob(".long.*.tmp.csv"))
            return temporary and temporary[0].stat().st_size > 100_000
        _wait_for(running, proc=proc, what="rows on disk")
        assert list(private_tmp.glob("ftlm-ssp-*"))            # the extraction folder exists while it runs
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert err.strip().splitlines() == ["ftlm: error: terminated (SIGTERM)"]
    partial = tmp_path / "long.ftlm-partial.csv"
    data = read_csv(partial)
    assert len(data) >= 1000 and np.allclose(np.diff(data["time"]), 0.001)
    lines = partial.read_text().splitlines()
    assert len(lines) == len(data) + 1 and all(line.count(",") == lines[0].count(",") for line in lines)
    assert not out.exists() and list(private_tmp.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain.ssp", "long.ftlm-partial.csv", "tmp"]


# -- sweeps ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def crash_ssp(tmp_path_factory, built_products):
    folder = tmp_path_factory.mktemp("crash")
    fmu = build_fault_fmu("Crasher", folder / "fmus")
    return add_component(built_products["FTLM"], folder / "FTLM_crash.ssp", "crash", fmu, CRASH_CONNECTORS)


def _spec(tmp_path, ssp, grid, name="spec.toml"):
    spec = tmp_path / name
    spec.write_text(f'ssp = "{ssp.as_posix()}"\nparameter_set = "paper-simulation"\nstop_time = 0.1\n'
                    f'step_size = 0.001\n[grid]\n{grid}\n[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    return spec


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_killing_a_sweep_kills_its_workers_and_removes_their_folders(tmp_path, private_tmp, crash_ssp, how):
    """Killing a sweep's parent (TERM or KILL) used to leave its workers running forever.
    Both workers hang in a run (the Crasher FMU sleeps); the sweep is killed; the workers
    die with it (PR_SET_PDEATHSIG) and the scratch folder with their extractions goes."""
    spec = _spec(tmp_path, crash_ssp, '"crash.mode" = [3.0]\n"crash.at" = [0.0, 0.01]')
    proc = subprocess.Popen([sys.executable, "-m", "ftlm.cli", "sweep", str(spec), "--workers", "2", "--quiet"],
                            stderr=subprocess.PIPE, text=True, env=_env(private_tmp))
    try:
        def workers():
            pids = [p for p in _children(proc.pid) if "spawn_main" in _cmdline(p)]
            return pids if len(pids) == 2 else None
        pids = _wait_for(workers, proc=proc, what="two workers")
        # both have extracted their SSP (warm-up done): the runs are next, and hang
        _wait_for(lambda: len(list(private_tmp.glob("ftlm-sweep-*/worker-*/ftlm-ssp-*"))) >= 2, proc=proc,
                  what="the workers' extraction folders")
        time.sleep(1.0)
        proc.send_signal(how)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    if how == signal.SIGTERM:
        assert proc.returncode == 143 and err.strip().splitlines() == ["ftlm: error: terminated (SIGTERM)"], err
    else:
        assert proc.returncode == -signal.SIGKILL
    _wait_for(lambda: not any(map(_alive, pids)), timeout=15, what="the workers to die")
    _wait_for(lambda: list(private_tmp.iterdir()) == [], timeout=15, what="the scratch folder to go")
    csv_lines = (tmp_path / "out" / "runs.csv").read_text().splitlines()
    assert csv_lines and all(line.count(",") == csv_lines[0].count(",") for line in csv_lines)


def test_killed_and_timed_out_workers_leave_no_extraction_folder(tmp_path, crash_ssp, monkeypatch):
    """Timed-out sweep runs used to leave their extraction folders in /tmp: one run kills
    its worker (os._exit), one hangs past the timeout (worker SIGKILLed), one is fine."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    spec = _spec(tmp_path, crash_ssp, '"crash.mode" = [1.0, 3.0, 0.0]\n"crash.at" = [0.0]')
    report = run_sweep(load_spec(spec), workers=1, timeout=4.0, quiet=True)   # clock starts after warm-up
    assert report.counts == {"ok": 1, "failed": 1, "timeout": 1}
    statuses = {r["crash.mode"]: r["status"] for r in read_rows(tmp_path / "out")}
    assert statuses == {1.0: "failed", 3.0: "timeout", 0.0: "ok"}
    assert list(tmp.iterdir()) == []


def test_grid_over_the_limit_is_refused_before_it_is_expanded(tmp_path, built_products):
    """A grid of 10^9 points used to be materialised (17 GB after 60 s); 10^6 samples spent
    65 s in expansion with no output. Both are refused at once, before any run exists."""
    values = "[" + ", ".join(str(0.001 * i) for i in range(1000)) + "]"
    cases = [(f'"plant.Ks1" = {values}\n"plant.Ks2" = {values}\n"plant.B1" = {values}',
              "grid 1000 x 1000 x 1000: 1000000000 runs, more than the limit"),
             ('"plant.Ks1" = [1.0]\n[random]\n"plant.b_r1" = { dist = "uniform", low = 0.5, high = 1.5 }',
              "grid 1 x 1000000 samples: 1000000 runs, more than the limit")]
    for body, message in cases:
        spec = _spec(tmp_path, built_products["FTLM"], body)
        if "samples" in message:
            spec.write_text(spec.read_text().replace("step_size = 0.001\n", "step_size = 0.001\nsamples = 1000000\n"))
        started = time.perf_counter()
        with pytest.raises(FtlmError, match=message) as raised:
            load_spec(spec)
        assert time.perf_counter() - started < 5.0
        assert f"{MAX_RUNS} runs per sweep" in str(raised.value)
    from ftlm.studies.settling import settling_runs, settling_spec

    spec = settling_spec(built_products["FTLM"].parent, tmp_path / "s", "paper-simulation", 1.0, 1e-3, 0.5)
    with pytest.raises(FtlmError, match=r"--points 1000000: 2000000 runs, more than the limit"):
        settling_runs(spec, 10 ** 6)


def test_workers_are_capped_at_the_number_of_runs(tmp_path, built_products, monkeypatch, capsys):
    """--workers 32 for one run used to start 32 workers."""
    started = []
    original = sweep_module._Slot.__init__

    def counting(self, *args, **kwargs):
        started.append(1)
        original(self, *args, **kwargs)

    monkeypatch.setattr(sweep_module._Slot, "__init__", counting)
    spec = _spec(tmp_path, built_products["FTLM"], '"plant.m_payload" = [0.0]')
    report = run_sweep(load_spec(spec), workers=32)
    assert report.counts["ok"] == 1 and len(started) == 1
    assert "1 to run on 1 local worker process(es)" in capsys.readouterr().err
