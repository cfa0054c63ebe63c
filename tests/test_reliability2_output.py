"""Reliability II, item 1: result files that cannot be lost or mixed (issue 16; docs/reliability.md).

Every final file goes through ftlm_io.atomic: an exclusive temporary file beside
the target renamed over it, refusal of targets that are inputs, directories,
links or devices, one advisory lock per output (or results folder), and a write
failure (disk full) cut back to complete records.
"""
from __future__ import annotations

import errno
import os
import resource
import signal
import stat
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm.cli import main
from ftlm_io import atomic
from ftlm_io.errors import FtlmError
from ftlm_cosim.master import simulate
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def chain(tmp_path, fmus, stop="1.0", name="chain.ssp"):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0, "ramp.b": 0.0, "gain.k": 2.0})})
    return make_ssp(tmp_path / name, chain_ssd(system_binding=binding, stop=stop), files)


def one_error_line(capsys, code, expected_code=1) -> str:
    err = capsys.readouterr().err
    assert code == expected_code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ftlm: error: ") and "Traceback" not in err, err
    return lines[0]


def _run(ssp, *args):
    return main(["run", str(ssp), "--step-size", "0.01", "--quiet", *args])


# -- what may be replaced ---------------------------------------------------------------------
def test_output_onto_an_input_file_is_refused(tmp_path, test_fmus, capsys):
    """--output equal to the SSP (it used to overwrite the SSP with the CSV), to the
    --parameters file, to --replace's FMU; --save equal to the SSP or to the output."""
    ssp = chain(tmp_path, test_fmus)
    original = ssp.read_bytes()
    params = tmp_path / "q.ssv"
    params.write_bytes(ssv("q", {"gain.k": 3.0}))
    link = tmp_path / "same-ssp.csv"
    os.link(ssp, link)                                  # the same file under another name
    for args, what in [(["--output", str(ssp)], "chain.ssp"),
                       (["--output", str(tmp_path / "." / "chain.ssp")], "chain.ssp"),
                       (["--output", str(link)], "same-ssp.csv"),
                       (["--parameters", str(params), "--output", str(params)], "q.ssv")]:
        line = one_error_line(capsys, _run(ssp, *args))
        assert what in line and "is an input of this command" in line
    fmu = test_fmus["Gain"]
    fmu_bytes = fmu.read_bytes()
    line = one_error_line(capsys, _run(ssp, "--replace", f"gain={fmu}", "--output", str(fmu)))
    assert "Gain.fmu" in line and "is an input" in line
    line = one_error_line(capsys, _run(ssp, "--replace", f"gain={fmu}", "--save", str(ssp)))
    assert "--save" in line or "saved SSP" in line
    out = tmp_path / "r.csv"
    line = one_error_line(capsys, _run(ssp, "--replace", f"gain={fmu}", "--save", str(out), "--output", str(out)))
    assert "same file" in line
    assert ssp.read_bytes() == original and params.read_bytes() == ssv("q", {"gain.k": 3.0})
    assert fmu.read_bytes() == fmu_bytes and not out.exists()


def test_output_onto_a_device_fifo_directory_or_link_is_refused(tmp_path, test_fmus, capsys):
    """/dev/null (run as root it used to be replaced by a regular file), a FIFO, a
    directory, a symbolic link: one line each, nothing written."""
    ssp = chain(tmp_path, test_fmus)
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    link = tmp_path / "link.csv"
    link.symlink_to(victim)
    null_before = os.stat("/dev/null")
    for target, text in [("/dev/null", "is a character device"), (fifo, "is a FIFO"),
                         (folder, "is a directory"), (link, "is a symbolic link")]:
        line = one_error_line(capsys, _run(ssp, "--output", str(target)))
        assert str(target) in line and text in line
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == null_before.st_rdev
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and not list(folder.iterdir())
    assert victim.read_text() == "precious\n" and link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain.ssp", "folder.csv", "link.csv", "pipe.csv",
                                                           "victim.txt"]


def test_symlink_planted_at_the_partial_name_is_replaced_not_followed(tmp_path, test_fmus):
    """A failed run keeps its rows as <stem>.ftlm-partial.csv: a symbolic link planted there is
    replaced by the partial file, the file it pointed to is untouched."""
    ssp = chain(tmp_path, test_fmus)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    partial = tmp_path / "r.ftlm-partial.csv"
    partial.symlink_to(victim)
    with pytest.raises(FtlmError, match=r"partial result kept in .*r\.ftlm-partial\.csv"):
        simulate(ssp, stop_time=1.0, step_size=0.01, output=tmp_path / "r.csv",
                 overrides={"integ.fail_at": 0.305}, progress=False)
    assert victim.read_text() == "precious\n"
    assert not partial.is_symlink() and partial.is_file()
    assert len(read_csv(partial)) == 31 and not (tmp_path / "r.csv").exists()
    # and a symbolic link at the temporary file's name cannot be hit: it is random and O_EXCL
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_files_get_the_permissions_of_new_files(tmp_path, built_products):
    """build/*.ssp used to be 0600 (mkstemp); results follow the umask like any new file."""
    from ssp.writer import write_package

    for name in ("FTLM", "FTLM_PSF"):
        assert stat.S_IMODE(built_products[name].stat().st_mode) == 0o666 & ~_umask()
    old = os.umask(0o022)
    try:
        write_package(tmp_path / "a.ssp", {"SystemStructure.ssd": b"<x/>"})
        atomic.write_text(tmp_path / "a.txt", "x")
        os.umask(0o077)
        write_package(tmp_path / "b.ssp", {"SystemStructure.ssd": b"<x/>"})
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.ssp").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "b.ssp").stat().st_mode) == 0o600


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# -- one writer at a time -------------------------------------------------------------------
def _wait_for(predicate, timeout=60.0, proc=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"process ended early: {proc.stderr.read() if proc.stderr else ''}")
        time.sleep(0.05)
    pytest.fail("timed out")


def test_two_runs_with_the_same_output_second_fails_naming_the_first(tmp_path, test_fmus):
    """Two `ftlm run --output r.csv` at once used to both exit 0 with a final file mixing
    both runs. Now the second fails at once, naming the first's pid; the first's file is whole."""
    ssp = chain(tmp_path, test_fmus, stop="30")          # a few seconds: still running when the second starts
    out = tmp_path / "r.csv"
    cmd = [sys.executable, "-m", "ftlm.cli", "run", str(ssp), "--step-size", "0.0005", "--output", str(out), "--quiet"]
    first = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: (tmp_path / ".r.csv.ftlm-lock").exists(), proc=first)
        started = time.monotonic()
        second = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        waited = time.monotonic() - started
        assert first.poll() is None, "the first run ended before the second started: make it longer"
        _, first_err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 1 and len(lines) == 1, second.stderr
    assert "r.csv: another process is writing this result CSV" in lines[0] and f"pid {first.pid}" in lines[0]
    assert waited < 30                                   # failed fast, did not run the simulation
    assert first.returncode == 0, first_err
    data = read_csv(out)
    assert len(data) == 60001 and np.allclose(np.diff(data["time"]), 0.0005)
    assert not (tmp_path / ".r.csv.ftlm-lock").exists()      # released and removed


def test_lock_is_reentrant_in_one_process_exclusive_between_processes(tmp_path):
    target = tmp_path / "x.csv"
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {ROOT!r})
        from ftlm_io.atomic import locked
        with locked({str(target)!r}):
            print("locked", flush=True)
            time.sleep(60)
    """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(FtlmError, match=rf"x.csv: another process is writing this output \(pid {holder.pid}: "):
            atomic.write_text(target, "mine")
        assert not target.exists()
    finally:
        holder.kill()
        holder.wait()
    # the holder died without releasing: its lock went with it, the stale file is taken over
    with atomic.locked(target), atomic.locked(target):   # re-entrant within a process
        atomic.write_text(target, "mine")
    assert target.read_text() == "mine" and not (tmp_path / ".x.csv.ftlm-lock").exists()


def _sweep_spec(tmp_path, built_products, name, grid):
    spec = tmp_path / name
    spec.write_text(f'ssp = "{built_products["FTLM"].as_posix()}"\nparameter_set = "paper-simulation"\n'
                    f'stop_time = 0.3\nstep_size = 0.001\n[grid]\n"plant.m_payload" = {grid}\n'
                    f'[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    return spec


def test_second_sweep_into_the_same_folder_fails_and_no_run_is_lost(tmp_path, built_products):
    """Two sweeps into one folder used to both exit 0 with runs.csv keeping 2 of 4 runs."""
    a = _sweep_spec(tmp_path, built_products, "a.toml", "[0.0, 0.05, 0.1, 0.15]")
    b = _sweep_spec(tmp_path, built_products, "b.toml", "[0.2, 0.25]")
    cmd = [sys.executable, "-m", "ftlm.cli", "sweep", "--workers", "1", "--quiet"]
    first = subprocess.Popen(cmd + [str(a)], stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: (tmp_path / "out" / ".ftlm.lock").exists(), proc=first)
        second = subprocess.run(cmd + [str(b)], capture_output=True, text=True, timeout=120)
        assert first.poll() is None, "the first sweep ended before the second started"
        _, first_err = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 1 and len(lines) == 1, second.stderr
    assert "another process is writing this sweep results folder" in lines[0] and f"pid {first.pid}" in lines[0]
    assert first.returncode == 0, first_err
    from ftlm_batch.sweep import read_rows

    rows = read_rows(tmp_path / "out")
    assert sorted(r["plant.m_payload"] for r in rows) == [0.0, 0.05, 0.1, 0.15]
    assert all(r["status"] == "ok" for r in rows)


def test_runs_csv_is_appended_never_rewritten(tmp_path):
    """A resumed sweep appends; a line cut short by a crash is cut off before the next one."""
    from ftlm_batch.sweep import ResultStore

    folder = tmp_path / "out"
    columns = ["run_id", "index", "status", "error"]
    store = ResultStore(folder, columns, set())
    store.add({"run_id": "a", "index": 0, "status": "ok", "error": ""})
    store.close()
    csv = folder / "runs.csv"
    before = csv.read_bytes()
    with open(csv, "ab") as f:
        f.write(b"b,1,o")                              # a crash in the middle of a row
    inode = csv.stat().st_ino
    store = ResultStore(folder, columns, set())
    assert list(store.rows) == ["a"]
    store.add({"run_id": "b", "index": 1, "status": "failed", "error": "x"})
    store.add({"run_id": "a", "index": 0, "status": "ok", "error": "again"})
    store.close()
    after = csv.read_bytes()
    assert after.startswith(before) and after[len(before):] == b"b,1,failed,x\r\na,0,ok,again\r\n"
    assert csv.stat().st_ino == inode                   # the same file, grown: never replaced


# -- disk full ------------------------------------------------------------------------------------
def test_disk_full_while_writing_the_csv_is_one_line_and_keeps_complete_rows(tmp_path, test_fmus, monkeypatch):
    """ENOSPC in the middle of a block of rows: one FtlmError naming the file; the partial
    file holds only complete rows (the block that failed is cut back)."""
    ssp = chain(tmp_path, test_fmus, stop="10")          # about 500 kB of CSV
    real_write = os.write
    budget = {"bytes": 150_000}

    def write(fd, data):
        if budget["bytes"] <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = real_write(fd, bytes(data)[:min(len(data), budget["bytes"])])   # a short write, then full
        budget["bytes"] -= n
        return n

    monkeypatch.setattr(os, "write", write)
    with pytest.raises(FtlmError) as raised:
        simulate(ssp, step_size=0.001, output=tmp_path / "r.csv", progress=False)
    monkeypatch.undo()
    message = str(raised.value)
    assert "r.csv: cannot write the result CSV: No space left on device" in message
    assert "partial result kept in" in message and "\n" not in message
    lines = (tmp_path / "r.ftlm-partial.csv").read_text().splitlines()
    assert len(lines) > 1000 and all(line.count(",") == lines[0].count(",") for line in lines)
    assert (tmp_path / "r.ftlm-partial.csv").read_bytes().endswith(b"\n")
    data = read_csv(tmp_path / "r.ftlm-partial.csv")
    assert len(data) == len(lines) - 1 and np.allclose(np.diff(data["time"]), 0.001)
    assert not (tmp_path / "r.csv").exists()


def test_file_size_limit_in_a_real_process_is_one_line(tmp_path, test_fmus):
    """The kernel refusing the write (RLIMIT_FSIZE, EFBIG: what a full disk does with
    ENOSPC) to a real `ftlm run`: exit 1, one line naming the file, complete rows kept."""
    ssp = chain(tmp_path, test_fmus, stop="60")          # about 3 MB of CSV

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))   # above every extracted file

    out = tmp_path / "r.csv"
    proc = subprocess.run([sys.executable, "-m", "ftlm.cli", "run", str(ssp), "--step-size", "0.001",
                           "--output", str(out), "--quiet"], capture_output=True, text=True, timeout=120,
                          preexec_fn=limit)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "r.csv: cannot write the result CSV: File too large" in lines[0] and "r.ftlm-partial.csv" in lines[0]
    partial = (tmp_path / "r.ftlm-partial.csv").read_text().splitlines()
    assert all(line.count(",") == partial[0].count(",") for line in partial) and len(partial) > 1000
    assert not out.exists()


def test_disk_full_on_a_small_result_file_keeps_the_old_one(tmp_path, monkeypatch):
    target = tmp_path / "metrics.json"
    target.write_text("old\n")

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", full)
    with pytest.raises(FtlmError, match=r"metrics.json: cannot write the output: No space left on device"):
        atomic.write_text(target, "new\n")
    monkeypatch.undo()
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_disk_full_while_appending_to_runs_csv_cuts_back(tmp_path, monkeypatch):
    from ftlm_batch.sweep import ResultStore

    store = ResultStore(tmp_path / "out", ["run_id", "index"], set())
    store.add({"run_id": "a", "index": 0})
    real_write = os.write

    def half(fd, data):
        real_write(fd, bytes(data)[:2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", half)
    with pytest.raises(FtlmError, match=r"runs.csv: cannot write the sweep results: No space left on device"):
        store.add({"run_id": "bbbb", "index": 1})
    monkeypatch.undo()
    store.close()
    assert (tmp_path / "out" / "runs.csv").read_bytes() == b"run_id,index\r\na,0\r\n"
