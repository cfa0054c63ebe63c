"""A full disk or a file-size limit while the master writes its result: one error line naming the
file, and a partial result every reader opens (CSV: complete rows; Parquet: complete row groups
with a footer of their own, ftlm_cosim.parquet_footer).

ENOSPC comes from a real, small tmpfs where the test may mount one (root), else from a
fault-injecting os.write; EFBIG from RLIMIT_FSIZE in a real `ftlm run` subprocess.
"""
from __future__ import annotations

import contextlib
import errno
import io
import os
import resource
import signal
import subprocess
import sys

import numpy as np
import pytest
from fmpy.util import read_csv

import ftlm_cosim.result_writers as result_writers
from ftlm_cosim.master import simulate
from ftlm_io.errors import FtlmError
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401

pq = pytest.importorskip("pyarrow.parquet")
pa = pytest.importorskip("pyarrow")

WHAT = {".csv": "result CSV", ".parquet": "result Parquet file"}


def chain(tmp_path, fmus, stop):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0, "ramp.b": 1.0, "gain.k": 2.0})})
    return make_ssp(tmp_path / "chain.ssp", chain_ssd(system_binding=binding, stop=stop), files)


def read_rows(path):
    """The partial result as {column: values}, by the format's own reader."""
    if path.suffix == ".parquet":
        table = pq.read_table(path)
        return {name: table.column(name).to_numpy() for name in table.column_names}
    data = read_csv(path)
    return {name: data[name] for name in data.dtype.names}


def assert_complete_rows(partial, h=0.001):
    rows = read_rows(partial)
    assert len(rows["time"]) > 0 and rows["time"][0] == 0.0
    assert np.allclose(np.diff(rows["time"]), h)
    assert np.isfinite(rows["integ.x"]).all()
    if partial.suffix == ".csv":
        lines = partial.read_bytes().split(b"\n")
        assert lines[-1] == b"" and all(line.count(b",") == lines[0].count(b",") for line in lines[:-1])
    return rows


def assert_no_leftovers(folder, kept):
    """Only the partial result: no temporary file, no lock."""
    assert sorted(p.name for p in folder.iterdir()) == sorted(kept)


# -- the footer cut to its first row groups ---------------------------------------------------
@pytest.mark.parametrize("groups, keep", [(3, 2), (3, 1), (20, 17), (40, 15), (1, 1), (3, 0)])
def test_a_parquet_footer_cut_to_its_first_row_groups_reads_back(groups, keep):
    from ftlm_cosim.parquet_footer import file_tail, footer_of_first_row_groups, split_file_tail

    rng = np.random.default_rng(groups)
    rows = 100
    table = pa.table({"time": np.arange(groups * rows, dtype=float), "y": rng.normal(size=groups * rows)})
    buffer = io.BytesIO()
    pq.write_table(table, buffer, row_group_size=rows, compression="snappy", use_dictionary=False,
                   write_page_index=False)
    data = buffer.getvalue()
    meta = pq.read_metadata(io.BytesIO(data))
    assert meta.num_row_groups == groups
    if keep:
        chunk = meta.row_group(keep - 1).column(meta.num_columns - 1)
        end = chunk.data_page_offset + chunk.total_compressed_size
    else:
        end = 4
    cut = data[:end] + file_tail(footer_of_first_row_groups(split_file_tail(data), keep, keep * rows))
    back = pq.read_table(io.BytesIO(cut))
    assert back.num_rows == keep * rows and pq.read_metadata(io.BytesIO(cut)).num_row_groups == keep
    assert back.equals(table.slice(0, keep * rows))


# -- ENOSPC ------------------------------------------------------------------------------------
@contextlib.contextmanager
def small_tmpfs(folder, size):
    folder.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                             capture_output=True).returncode == 0
    try:
        yield mounted
    finally:
        if mounted:
            subprocess.run(["umount", str(folder)], check=True)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_full_tmpfs_keeps_a_readable_partial_and_names_the_file(tmp_path, test_fmus, monkeypatch, suffix):
    """A real ENOSPC: the result goes to a 192 kB tmpfs; the run needs more."""
    ssp = chain(tmp_path, test_fmus, stop="20")
    monkeypatch.setattr(result_writers.ParquetWriter, "ROW_GROUP_ROWS", 1000)
    with small_tmpfs(tmp_path / "full", "192k") as mounted:
        if not mounted:
            pytest.skip("cannot mount a tmpfs here (not root?); the injected ENOSPC tests cover it")
        out = tmp_path / "full" / f"r{suffix}"
        with pytest.raises(FtlmError) as raised:
            simulate(ssp, step_size=0.001, output=out, progress=False)
        message = str(raised.value)
        partial = out.with_name(f"r.ftlm-partial{suffix}")
        assert message.startswith(f"{out}: cannot write the {WHAT[suffix]}: No space left on device")
        assert f"(partial result kept in {partial})" in message and "\n" not in message
        rows = assert_complete_rows(partial)
        assert 1000 <= len(rows["time"]) < 20001
        assert_no_leftovers(out.parent, [partial.name])


def _small_disk(monkeypatch, temporary_glob, capacity):
    """os.write to the result's temporary file as on a disk of ``capacity(index, size, data)``
    bytes (None: unlimited so far): a write is cut short at the capacity, the next one raises
    ENOSPC; space freed by a truncation is free again."""
    real_write = os.write
    calls = [0]

    def write(fd, data):
        try:
            name = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            name = ""
        if temporary_glob in os.path.basename(name):
            calls[0] += 1
            offset = os.lseek(fd, 0, os.SEEK_CUR)
            limit = capacity(calls[0], offset, data)
            if limit is not None:
                room = limit - offset
                if room <= 0:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                data = bytes(data)[:room]
        return real_write(fd, data)

    monkeypatch.setattr(os, "write", write)


def test_parquet_disk_full_mid_run_keeps_the_complete_row_groups(tmp_path, test_fmus, monkeypatch):
    """The disk fills in the middle of the 6th row group: the partial holds the first 5 (5000 rows)."""
    ssp = chain(tmp_path, test_fmus, stop="20")
    monkeypatch.setattr(result_writers.ParquetWriter, "ROW_GROUP_ROWS", 1000)
    capacity = [None]

    def disk(i, offset, data):
        if i == 7:   # write 1: the magic; writes 2..6: row groups 1..5; write 7: the 6th, half fits
            capacity[0] = offset + len(data) // 2
        return capacity[0]

    _small_disk(monkeypatch, ".tmp.parquet", disk)
    out = tmp_path / "r.parquet"
    with pytest.raises(FtlmError) as raised:
        simulate(ssp, step_size=0.001, output=out, progress=False)
    monkeypatch.undo()
    assert str(raised.value).startswith(f"{out}: cannot write the result Parquet file: No space left on device")
    assert f"(partial result kept in {tmp_path / 'r.ftlm-partial.parquet'})" in str(raised.value)
    rows = assert_complete_rows(tmp_path / "r.ftlm-partial.parquet")
    assert len(rows["time"]) == 5000
    assert not out.exists() and not list(tmp_path.glob(".r.*"))


def test_parquet_footer_that_does_not_fit_drops_the_last_row_group(tmp_path, test_fmus, monkeypatch):
    """The disk fills exactly at a row group's end: its footer does not fit (10 bytes left); the
    footer of one row group fewer does, in the room the dropped row group leaves."""
    ssp = chain(tmp_path, test_fmus, stop="20")
    monkeypatch.setattr(result_writers.ParquetWriter, "ROW_GROUP_ROWS", 1000)
    capacity = [None]

    def disk(i, offset, data):
        if i == 6:   # the 5th row group finds 10 bytes: 4 row groups on disk
            capacity[0] = offset + 10
        return capacity[0]

    _small_disk(monkeypatch, ".tmp.parquet", disk)
    with pytest.raises(FtlmError, match="No space left on device"):
        simulate(ssp, step_size=0.001, output=tmp_path / "r.parquet", progress=False)
    monkeypatch.undo()
    partial = tmp_path / "r.ftlm-partial.parquet"
    rows = assert_complete_rows(partial)
    assert len(rows["time"]) == 3000 and pq.read_metadata(partial).num_row_groups == 3
    assert partial.stat().st_size <= capacity[0]


def test_parquet_disk_full_on_the_first_row_group_keeps_nothing(tmp_path, test_fmus, monkeypatch):
    """No complete row group: no partial file (an empty one would only hide the error)."""
    ssp = chain(tmp_path, test_fmus, stop="3")
    monkeypatch.setattr(result_writers.ParquetWriter, "ROW_GROUP_ROWS", 1000)
    _small_disk(monkeypatch, ".tmp.parquet", lambda i, offset, data: offset if i >= 2 else None)
    out = tmp_path / "r.parquet"
    with pytest.raises(FtlmError, match="r.parquet: cannot write the result Parquet file: No space left"):
        simulate(ssp, step_size=0.001, output=out, progress=False)
    monkeypatch.undo()
    assert not list(tmp_path.glob("*.parquet")) and not list(tmp_path.glob(".r.*"))


# -- RLIMIT_FSIZE -------------------------------------------------------------------------------
RUN_WITH_SMALL_ROW_GROUPS = ("import sys; import ftlm_cosim.result_writers as w; w.ParquetWriter.ROW_GROUP_ROWS = 2000; "
                             "from ftlm.cli import main; sys.exit(main(sys.argv[1:]))")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_file_size_limit_keeps_a_readable_partial_in_a_real_run(tmp_path, test_fmus, suffix):
    """The kernel refuses the write (EFBIG) at 1 MB in a real `ftlm run`: exit 1, one line naming
    the file and the partial, which its reader opens (it used to keep nothing for Parquet)."""
    ssp = chain(tmp_path, test_fmus, stop="200" if suffix == ".parquet" else "60")

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))   # above every extracted file

    results = tmp_path / "results"
    results.mkdir()
    out = results / f"r{suffix}"
    proc = subprocess.run([sys.executable, "-c", RUN_WITH_SMALL_ROW_GROUPS, "run", str(ssp), "--step-size", "0.001",
                           "--output", str(out), "--quiet"], capture_output=True, text=True, timeout=300,
                          preexec_fn=limit)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    partial = out.with_name(f"r.ftlm-partial{suffix}")
    assert lines[0].startswith(f"ftlm: error: {out}: cannot write the {WHAT[suffix]}: File too large"), lines[0]
    assert str(partial) in lines[0]
    rows = assert_complete_rows(partial)
    assert len(rows["time"]) >= 2000 and partial.stat().st_size <= 1_000_000
    assert_no_leftovers(results, [partial.name])
