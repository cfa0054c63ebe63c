"""Local batch workers are capped at the cores this process may use (ftlm_batch.workers): asking
for more starts no more processes than cores, and says so in one line on stderr. The core count
is monkeypatched, so the tests do not depend on the machine."""
from __future__ import annotations

import os

import pytest

from ftlm_batch import workers as workers_module
from ftlm_batch.workers import cap_workers, usable_cores


def test_usable_cores_is_the_affinity_else_the_cpu_count(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 3, 5}, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 64)
    assert usable_cores() == 3
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)   # macOS, Windows
    assert usable_cores() == 64


@pytest.mark.parametrize("requested, expected, says", [(12, 2, True), (3, 2, True), (2, 2, False),
                                                       (1, 1, False), (None, 2, False)])
def test_more_workers_than_cores_gives_the_cores_and_one_line(monkeypatch, capsys, requested, expected, says):
    monkeypatch.setattr(workers_module, "usable_cores", lambda: 2)
    assert cap_workers(requested) == expected
    err = capsys.readouterr().err
    if says:
        assert err == f"ftlm: --workers {requested} is more than the 2 core(s) this process may use: capped at 2\n"
    else:
        assert err == ""


def test_sweep_with_more_workers_than_cores_starts_the_cores(tmp_path, monkeypatch, capsys, built_products):
    from ftlm_batch import sweep
    from ftlm_batch.spec import load_spec

    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(f'ssp = "{built_products["FTLM"].as_posix()}"\n'
                         'parameter_set = "paper-simulation"\nstop_time = 0.05\nstep_size = 0.001\n'
                         '[grid]\n"plant.theta1_0" = [0.0, 0.1]\n'
                         f'[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    started = []
    real_backend = sweep.LocalBackend

    def recording_backend(workers, sources):
        started.append(workers)
        return real_backend(workers, sources)

    monkeypatch.setattr(workers_module, "usable_cores", lambda: 1)
    monkeypatch.setattr(sweep, "LocalBackend", recording_backend)
    report = sweep.run_sweep(load_spec(spec_file), workers=12)
    assert started == [1]   # two runs, one core: one worker process, not two
    assert report.counts["ok"] == 2
    err = capsys.readouterr().err
    assert "ftlm: --workers 12 is more than the 1 core(s) this process may use: capped at 1\n" in err
    assert "to run on 1 local worker process(es)" in err
