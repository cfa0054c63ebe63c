"""The core install carries what running needs; a command that needs an extra says which, in one line."""
import sys
from pathlib import Path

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
