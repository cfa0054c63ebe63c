"""Every script in examples/ runs (as a user runs it: python examples/NAME.py, here from another
folder with FTLM_BUILD_DIR pointing at the session's build) and prints what it says it computes."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"


def _run(built_products, tmp_path, name, *args):
    env = dict(os.environ, FTLM_BUILD_DIR=str(built_products["FTLM"].parent))
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_every_example_has_a_test():
    tested = {"fmpy_plant_with_input_table.py", "fmpy_ssp_with_a_named_set.py", "master_parameter_loop.py",
              "dask_sweep.py"}
    assert {p.name for p in EXAMPLES.glob("*.py") if not p.name.startswith("_")} == tested


def test_fmpy_simulate_fmu_with_an_input_table(built_products, tmp_path):
    if "FTLMPlantNative" not in built_products:
        pytest.skip("the native FMUs need a C compiler")
    out = _run(built_products, tmp_path, "fmpy_plant_with_input_table.py")
    # the deadzone passes 2 - b_r1 = 1 N.m of the pulse, and the arm has moved
    m = re.search(r"rows 2001; tau1_applied 1\.000 N\.m .* theta1\(2 s\) = ([-0-9.]+) deg", out)
    assert m and float(m.group(1)) > 1.0, out


def test_fmpy_simulate_ssp_with_a_named_set(built_products, tmp_path):
    outs = {name: _run(built_products, tmp_path, "fmpy_ssp_with_a_named_set.py", name)
            for name in ("paper-experiment", "paper-simulation")}
    assert "paper-experiment: 27 values" in outs["paper-experiment"]
    # the set changes the run: different gains, different torque
    torque = {n: re.search(r"max \|tau1\| = ([0-9.]+)", o).group(1) for n, o in outs.items()}
    assert torque["paper-experiment"] != torque["paper-simulation"], outs


def test_master_api_in_a_loop_over_a_parameter(built_products, tmp_path):
    out = _run(built_products, tmp_path, "master_parameter_loop.py")
    rows = [line for line in out.splitlines() if line.startswith("m_payload")]
    assert len(rows) == 4
    peaks = [float(re.search(r"tau1_peak\s+([0-9.]+)", r).group(1)) for r in rows]
    assert len(set(peaks)) == 4   # a heavier payload needs another torque


def test_dask_sweep_from_python(built_products, tmp_path):
    out = _run(built_products, tmp_path, "dask_sweep.py", str(tmp_path / "sweep"))
    assert "3 runs (0 already done, 3 ok, 0 failed, 0 timeout this time)" in out
    assert (tmp_path / "sweep").is_dir()
    assert len([line for line in out.splitlines() if line.startswith("Ks2")]) == 3
