"""Our pythonfmu3 (FMI 3.0) FMUs in a host that is not a Python process, and at exit (issue 18, item 5).

The same questions as tests/test_host_env.py asks of the pythonfmu FMUs, with the
FMI 3.0 twin of its C host (tests/c_host/fmi3_host.c):

* after ``eval "$(ftlm host-env)"`` (libpython preloaded, PYTHONHOME/PYTHONPATH)
  the C host steps each pythonfmu3 FMU and gets fmpy's floats bit for bit;
* exit: pythonfmu3 0.3.4 has pythonfmu 0.7.0's exit defect (the same code): without
  fmu_src/pythonfmu_exit_guard.py valgrind shows the read of the freed interpreter
  state in finalizePythonInterpreter; with it the host exits 0 and valgrind is clean.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from c_host_tools import (C_HOST_DIR, compile_host, host_rows, model_scenario, needs_linux_cc, needs_valgrind,
                          run_host, single, unpack, valgrind_command)

HOST3_SOURCE = C_HOST_DIR / "fmi3_host.c"
MODELS = ("FTLMPlant", "FixedTimeController", "PSFController", "Reference")


@pytest.fixture(scope="module")
def c_host3(tmp_path_factory):
    return compile_host(HOST3_SOURCE, tmp_path_factory.mktemp("c_host3") / "fmi3_host")


@pytest.fixture(scope="module")
def unpacked3(built_products, tmp_path_factory):
    root = tmp_path_factory.mktemp("unpacked3")
    return {m: unpack(built_products[f"fmi3:{m}"], root / m) for m in MODELS}


@needs_linux_cc
@pytest.mark.parametrize("model", MODELS)
def test_c_host_steps_each_pythonfmu3_fmu_bit_for_bit_like_fmpy(c_host3, unpacked3, model):
    scenario = model_scenario(unpacked3[model])
    completed = run_host(c_host3, scenario.argv())
    host = host_rows(completed)
    assert len(host) == scenario.steps + 1 and len(host[0]) == len(scenario.outputs) + 1
    assert host == scenario.replay_with_fmpy()
    assert any(a != b for a, b in zip(host[1][1:], host[-1][1:]))   # it computed something
    assert completed.stderr.rstrip().endswith("host: done")


@needs_linux_cc
def test_c_host_sees_the_pythonfmu3_fmus_error_status_and_log_line(c_host3, unpacked3):
    """A non-finite input: fmi3Error from fmi3DoStep, the FMU's reason through the log callback."""
    u = unpacked3["FTLMPlant"]
    completed = run_host(c_host3, single(u, [], [("tau2", float("nan"), 0.0)], ["theta1"], steps=3).argv())
    assert completed.returncode == 6, completed.stderr
    assert "[FTLMPlant] Error logStatusError: non-finite input tau2 = nan" in completed.stderr
    assert "fmi3DoStep at t = 0 returned Error" in completed.stderr


@needs_linux_cc
@pytest.mark.parametrize("model", MODELS)
def test_c_host_exits_cleanly_after_loading_each_pythonfmu3_fmu(c_host3, unpacked3, model):
    u = unpacked3[model]
    base = single(u, [], [], [u.real_outputs()[0]], steps=10)
    for extra in [(), (), ("--dlclose",), ("--no-free",)]:
        completed = run_host(c_host3, base.argv(extra))
        assert completed.returncode == 0, f"{extra}: exit {completed.returncode}\n{completed.stderr[-2000:]}"


@needs_linux_cc
@needs_valgrind
def test_valgrind_pythonfmu3_has_pythonfmus_exit_defect_and_the_guard_fixes_it(c_host3, built_products, tmp_path):
    fmu = built_products["fmi3:FTLMPlant"]
    scenario = [("tau1", 1.0, 0.0)], ["theta1"]
    guarded = run_host(c_host3, single(unpack(fmu, tmp_path / "guarded"), [], *scenario, steps=2).argv(),
                        valgrind=valgrind_command())
    assert guarded.returncode == 0, guarded.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in guarded.stderr
    unguarded = run_host(c_host3, single(unpack(fmu, tmp_path / "unguarded", guard=False), [], *scenario,
                                             steps=2).argv(), valgrind=valgrind_command())
    assert unguarded.returncode != 0
    assert "Invalid read" in unguarded.stderr
    assert "finalizePythonInterpreter" in unguarded.stderr and "free'd" in unguarded.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the guard is Linux-only")
def test_guard_takes_the_pythonfmu3_libraries(built_products, tmp_path):
    """In this (Python) process: an FMI 3.0 FMU's library gets its exit handler, once."""
    import fmpy
    from fmpy import extract

    from fmu_tools import OpenedFMU3

    fmu = built_products["fmi3:Reference"]
    opened = [OpenedFMU3(str(fmu), unzip_dir=extract(str(fmu), unzipdir=str(tmp_path / "r")))]
    try:
        guard = sys.modules["pythonfmu_exit_guard"]
        binary = str(Path(opened[0].unzip_dir) / "binaries" / fmpy.platform_tuple / "Reference.so")
        assert list(guard._guarded.values()).count(binary) == 1
        assert binary not in guard.guard_pythonfmu_exit()
    finally:
        for o in opened:
            o.close()
