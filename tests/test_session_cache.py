"""The tests' session cache (tests/session_cache.py): work shared by the xdist workers is done
once, by one process, however many ask for it at once; a failed attempt records nothing."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from session_cache import shared, shared_paths


class _Factory:
    """What ``shared`` uses of pytest's tmp_path_factory."""

    def __init__(self, base: Path):
        self.base = base

    def getbasetemp(self) -> Path:
        return self.base


def test_the_work_is_done_once_and_its_result_given_to_every_caller(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    calls = []

    def make(folder):
        calls.append(folder)
        (folder / "product.txt").write_text("built")
        return {"product": str(folder / "product.txt")}

    first = shared_paths(_Factory(tmp_path), "thing", make)
    again = shared_paths(_Factory(tmp_path), "thing", make)
    assert first == again == {"product": tmp_path / "shared" / "thing" / "product.txt"}
    assert calls == [tmp_path / "shared" / "thing"] and first["product"].read_text() == "built"


def test_a_failed_attempt_records_nothing_and_the_next_caller_starts_afresh(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)

    def broken(folder):
        (folder / "half-written").write_text("")
        raise RuntimeError("compiler crashed")

    with pytest.raises(RuntimeError, match="compiler crashed"):
        shared(_Factory(tmp_path), "thing", broken)
    assert not (tmp_path / "shared" / "thing.json").exists()
    assert shared(_Factory(tmp_path), "thing", lambda folder: sorted(p.name for p in folder.iterdir())) == []


def test_a_worker_shares_the_folder_of_its_session(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    worker_base = tmp_path / "popen-gw1"
    worker_base.mkdir()
    assert shared(_Factory(worker_base), "n", lambda folder: folder.name) == "n"
    assert (tmp_path / "shared" / "n.json").is_file()


WORKER = """
import sys, time
from pathlib import Path
sys.path.insert(0, {tests!r})
from session_cache import shared

class Factory:
    def getbasetemp(self):
        return Path({base!r})

def make(folder):
    with open({log!r}, "a") as log:
        log.write("made\\n")
    time.sleep(0.5)   # the other process asks meanwhile
    return 42

print(shared(Factory(), "slow", make))
"""


def test_two_processes_asking_at_once_do_the_work_once(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    log = tmp_path / "log.txt"
    code = WORKER.format(tests=str(Path(__file__).parent), base=str(tmp_path), log=str(log))
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [p.communicate(timeout=120)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    assert outputs == ["42\n", "42\n"]
    assert log.read_text() == "made\n"
    assert json.loads((tmp_path / "shared" / "slow.json").read_text()) == 42
