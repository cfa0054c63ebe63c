"""The core install carries what running needs; a command that needs an extra says which, in one line."""
import ctypes
import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ImportError:   # Python 3.10
    import tomli as tomllib

from ftlm_io.errors import FtlmError

ROOT = Path(__file__).resolve().parents[1]


def test_a_dask_sweep_without_the_batch_extra_is_one_line_naming_it(monkeypatch):
    from ftlm_batch.sweep import DaskBackend

    monkeypatch.setitem(sys.modules, "distributed", None)   # what an install without the extra sees
    with pytest.raises(FtlmError) as raised:
        DaskBackend("tcp://127.0.0.1:1", {})
    message = str(raised.value)
    assert "\n" not in message and "pip install 'ftlm[batch]'" in message and "--scheduler" in message


def test_the_core_dependencies_leave_dask_and_scipy_to_the_extras():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = {d.split(">")[0].split("=")[0].split("[")[0].split(";")[0].strip() for d in project["dependencies"]}
    assert not core & {"dask", "distributed", "scipy"}, core
    assert any(d.startswith("dask[distributed]") for d in project["optional-dependencies"]["batch"])


def test_pyarrow_is_the_parquet_extra_and_the_tests_bring_it():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = {d.split(">")[0].split("=")[0].split("[")[0].split(";")[0].strip() for d in project["dependencies"]}
    extras = project["optional-dependencies"]
    assert "pyarrow" not in core, core
    assert [d for d in extras["parquet"] if d.startswith("pyarrow")], extras["parquet"]
    assert "ftlm[parquet]" in extras["test"]


def test_pyarrow_is_imported_only_where_parquet_is_written():
    """Each `import pyarrow` of the package sits inside a function that writes Parquet: none at a
    module's top, so importing any module (the CSV's path too) works without the extra."""
    import ast

    offenders = []
    for package in ("ftlm", "ftlm_batch", "ftlm_cosim", "ftlm_io", "ssp", "ftlm_analysis"):
        for path in sorted((ROOT / package).rglob("*.py")):
            for node in ast.parse(path.read_text()).body:   # module level only
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                    [node.module or ""] if isinstance(node, ast.ImportFrom) else []
                if any(n.split(".")[0] == "pyarrow" for n in names):
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, offenders


def test_a_parquet_result_without_pyarrow_is_one_line_naming_the_extra(tmp_path, monkeypatch):
    from ftlm_cosim.result_writers import RowLayout, result_writer

    monkeypatch.setitem(sys.modules, "pyarrow", None)   # what the core install sees
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    layout = RowLayout(2, np.empty(0), [0, 1], 10)
    with pytest.raises(FtlmError) as raised:
        result_writer(tmp_path / "r.parquet", ["time", "y"], layout)
    message = str(raised.value)
    assert "\n" not in message and "pip install 'ftlm[parquet]'" in message and "r.parquet" in message
    assert list(tmp_path.iterdir()) == []   # no file, no lock left
    # the CSV needs no extra
    writer = result_writer(tmp_path / "r.csv", ["time", "y"], layout)
    address, room, stride = writer.room()
    np.ctypeslib.as_array((ctypes.c_double * (room * stride)).from_address(address))[:4] = [0.0, 0.5, 1e-3, -0.0]
    writer.advance(2)
    writer.close(True)
    assert (tmp_path / "r.csv").read_bytes() == b'"time","y"\n0,0.5\n0.001,-0\n'


def test_a_sweep_without_pyarrow_keeps_runs_csv_and_drops_an_outdated_runs_parquet(tmp_path, monkeypatch):
    from ftlm_batch.sweep import ResultStore

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "runs.parquet").write_bytes(b"an earlier sweep's")
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    store = ResultStore(tmp_path / "out", ["run_id", "index", "x"], {"x"})
    try:
        store.add({"run_id": "a", "index": 0, "x": 0.25})
        assert store.write_parquet() is False
    finally:
        store.close()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["runs.csv"]
    assert (tmp_path / "out" / "runs.csv").read_text().splitlines() == ["run_id,index,x", "a,0,0.25"]


def test_the_readmes_lean_install_names_every_core_dependency():
    """The README's install without fmpy's unused requirements (cmake and three more) installs
    every other core dependency, and fmpy itself with --no-deps."""
    import re

    def name(requirement):
        return re.split(r"[<>=!;\[ ]", requirement, maxsplit=1)[0].strip().lower()

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = {name(d) for d in project["dependencies"]}
    lines = [line for line in (ROOT / "README.md").read_text().splitlines() if line.startswith(".venv/bin/pip install ")]
    with_deps = next(line for line in lines if "pythonfmu==" in line and "--no-deps" not in line)
    without = next(line for line in lines if "--no-deps" in line)
    quoted = lambda line: {name(r) for r in re.findall(r"'([^']+)'", line.partition("#")[0])}   # noqa: E731
    assert quoted(with_deps) == core - {"fmpy"}
    assert "fmpy" in quoted(without) and " . " in without and not {"cmake", "nbformat"} & quoted(without)
