"""Local sweep workers hold a second run queued behind the one they run (ftlm_batch.sweep,
LocalBackend.QUEUED): a crash costs only the run that caused it, the queued run is run
again on the replacement worker exactly once, and the timeout of a queued run is counted
from when it starts, not from when it was queued.

One worker, so every run after the first is queued behind another. The FTLM SSP gets one
more, unconnected component: the Crasher (os._exit at t >= at) or the Sleeper (sleeps
``seconds`` in its first step) of tests/ssp_fixtures.py.
"""
from __future__ import annotations

import csv

import pytest

from ftlm_batch import sweep as sweep_module
from ftlm_batch.spec import load_spec
from ftlm_batch.sweep import read_rows, run_sweep
from ssp_fixtures import add_component, build_fault_fmu


def _real_parameters(*names):
    return "".join(f'<ssd:Connector name="{n}" kind="parameter"><ssc:Real/></ssd:Connector>' for n in names)


def _spec(tmp_path, ssp, grid):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'ssp = "{ssp.as_posix()}"\nparameter_set = "paper-simulation"\nstop_time = 0.1\n'
                    f'step_size = 0.001\n[grid]\n{grid}\n[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    return load_spec(spec)


@pytest.fixture
def sends(monkeypatch):
    """Every run handed to a worker: (worker pid, run id, runs that worker held before it)."""
    record = []
    original = sweep_module._Slot.send

    def recording(self, run, task):
        record.append((self.process.pid, run.run_id, len(self.held)))
        return original(self, run, task)

    monkeypatch.setattr(sweep_module._Slot, "send", recording)
    return record


def _csv_run_ids(folder):
    with open(folder / "runs.csv", newline="") as f:
        return [row["run_id"] for row in csv.DictReader(f)]


def test_a_crash_costs_its_run_and_the_queued_run_is_run_again_once(tmp_path, built_products, sends):
    fmu = build_fault_fmu("Crasher", tmp_path / "fmus")
    ssp = add_component(built_products["FTLM"], tmp_path / "FTLM_crash.ssp", "crash", fmu,
                        _real_parameters("mode", "at"))
    # in spec order: two runs that crash their worker (os._exit(3) at t = 0 and at t = 0.05 s),
    # then two harmless ones; each crash has the next run queued behind it
    spec = _spec(tmp_path, ssp, '"crash.mode" = [1.0, 0.0]\n"crash.at" = [0.0, 0.05]')
    report = run_sweep(spec, workers=1, timeout=120.0, quiet=True)
    rows = {(r["crash.mode"], r["crash.at"]): r for r in read_rows(spec.output)}
    assert len(rows) == 4 and report.counts == {"ok": 2, "failed": 2, "timeout": 0}
    crashing = [rows[(1.0, 0.0)], rows[(1.0, 0.05)]]
    for row in crashing:
        assert row["status"] == "failed" and row["error"] == "worker process died (exit code 3)", row["error"]
    # every run is in runs.csv once: none lost, none run twice
    ids = _csv_run_ids(spec.output)
    assert sorted(ids) == sorted(r["run_id"] for r in rows.values())
    # the run queued behind a crashing one was sent to that worker, then (not started there) to
    # the replacement, where it ran once
    by_run = {}
    for pid, run_id, held in sends:
        by_run.setdefault(run_id, []).append((pid, held))
    queued_behind_crash = [sent for sent in by_run.values() if len(sent) == 2]
    assert queued_behind_crash, f"no run was queued behind a crashing one: {sends}"
    for (first_pid, held_then), (second_pid, _) in queued_behind_crash:
        assert held_then == 1 and first_pid != second_pid
    for run_id, sent in by_run.items():
        row = next(r for r in rows.values() if r["run_id"] == run_id)
        if row["status"] == "ok":
            assert row["worker"].endswith(f":{sent[-1][0]}")   # ran on the last worker it was sent to
    assert len(queued_behind_crash) == 2 and len(sends) == 6


def test_the_timeout_of_a_queued_run_starts_when_the_run_starts(tmp_path, built_products, sends):
    """Two runs of ~3 s each, queued on one worker, timeout 5 s: counted from when each run
    was sent, the second would time out at 5 s though it has run ~2 s; counted from its start,
    both are ok."""
    fmu = build_fault_fmu("Sleeper", tmp_path / "fmus")
    ssp = add_component(built_products["FTLM"], tmp_path / "FTLM_sleep.ssp", "sleep", fmu,
                        _real_parameters("seconds"))
    spec = _spec(tmp_path, ssp, '"sleep.seconds" = [3.0]\n"plant.theta1_0" = [0.0, 0.001]')
    report = run_sweep(spec, workers=1, timeout=5.0, quiet=True)
    rows = read_rows(spec.output)
    assert report.counts == {"ok": 2, "failed": 0, "timeout": 0}, [r["error"] for r in rows]
    assert [held for _, _, held in sends] == [0, 1]   # the second was queued behind the first
    assert len({pid for pid, _, _ in sends}) == 1
    for row in rows:
        assert 3.0 <= row["wall_time_s"] < 5.0
