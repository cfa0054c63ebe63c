"""Our pythonfmu FMUs in a host that is not a Python process (issue 13, items 3 and 4).

* ``ftlm host-env`` finds this interpreter's libpython and the environment a
  bare ``Py_Initialize()`` needs, and prints them as ``export`` lines;
* a C host (tests/c_host/fmi_host.c, compiled here with cc; no Python in the
  process until the FMU starts one) run after ``eval "$(ftlm host-env)"``
  steps each pythonfmu FMU and the Reference -> FixedTimeController chain, with
  logging on, and gets fmpy's floats bit for bit;
* exit: the C host and fmpy exit 0 after loading any of them, and valgrind
  finds no invalid access, where an FMU without fmu_src/pythonfmu_exit_guard.py
  shows pythonfmu 0.7.0's read of freed memory in finalizePythonInterpreter.
"""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from c_host_tools import (BARE_ENV, C_HOST_DIR, REFERENCES, STUB_GUARD, Scenario, compile_host, controller_inputs,
                          host_rows, model_scenario, needs_linux_cc, needs_valgrind, run_host, unpack,
                          valgrind_command)
from ftlm import host_env
from ftlm.cli import main
from ftlm_io.errors import FtlmError

HOST_SOURCE = C_HOST_DIR / "fmi_host.c"
PYTHONFMU_MODELS = ("FTLMPlant", "FixedTimeController", "PSFController", "Reference")


# ------------------------------------------------------------------ host-env itself
def test_host_env_prints_export_lines_that_eval_applies(capsys):
    env = host_env.host_environment()
    assert main(["host-env"]) == 0
    text = capsys.readouterr().out
    assert all(line.startswith(("#", "export ")) for line in text.splitlines())
    assert env.libpython.is_file() and env.libpython.name.startswith(f"libpython{sys.version_info[0]}.")
    assert env.variables["PYTHONHOME"] == sys.base_prefix
    if sys.prefix != sys.base_prefix:  # a venv: its site-packages (with numpy) must be on PYTHONPATH
        import numpy

        paths = env.variables["PYTHONPATH"].split(os.pathsep)
        assert any(Path(numpy.__file__).is_relative_to(p) for p in paths)
    # what a shell makes of it, with an LD_PRELOAD and a PYTHONPATH set before: both kept, after ours
    shown = subprocess.run(["sh", "-c", text + '\nprintf "%s\\n" "$LD_PRELOAD" "$PYTHONHOME" "$PYTHONPATH"'],
                           env={**BARE_ENV, "LD_PRELOAD": "/x/y.so", "PYTHONPATH": "/old"}, capture_output=True,
                           text=True, check=True).stdout.splitlines()
    assert shown[0] == f"{env.libpython}:/x/y.so"
    assert shown[1] == sys.base_prefix
    assert shown[2] == ":".join(p for p in (env.variables.get("PYTHONPATH"), "/old") if p)
    assert host_env.environ_for_host(env, {"LD_PRELOAD": "/x/y.so", "PYTHONPATH": "/old"})["LD_PRELOAD"] == shown[0]


def test_shell_lines_quote_awkward_paths():
    env = host_env.HostEnvironment("python", "3.11.7", Path('/o p/$x/"q"/libpython3.11.so'),
                                   {"PYTHONHOME": "/a b/`c`", "PYTHONPATH": "/s p"})
    shown = subprocess.run(["sh", "-c", "\n".join(host_env.shell_lines(env)) +
                            '\nprintf "%s\\n" "$LD_PRELOAD" "$PYTHONHOME" "$PYTHONPATH"'],
                           env=BARE_ENV, capture_output=True, text=True, check=True).stdout.splitlines()
    assert shown == ['/o p/$x/"q"/libpython3.11.so', "/a b/`c`", "/s p"]


def _fake_config(values):
    return lambda name: values.get(name)


def test_libpython_found_in_a_debian_style_multiarch_libdir(tmp_path):
    tag = f"{sys.version_info.major}.{sys.version_info.minor}{sys.abiflags}"
    lib = tmp_path / "x86_64-linux-gnu" / f"libpython{tag}.so.1.0"
    lib.parent.mkdir()
    lib.write_bytes(b"")
    config = _fake_config({"INSTSONAME": lib.name, "LDLIBRARY": f"libpython{tag}.a", "LIBDIR": str(tmp_path),
                           "MULTIARCH": "x86_64-linux-gnu", "Py_ENABLE_SHARED": 0})
    assert host_env.find_libpython(config, maps=str(tmp_path / "no-maps"), base_prefix=str(tmp_path)) == lib


def test_static_interpreter_without_libpython_is_one_clear_error(tmp_path):
    tag = f"{sys.version_info.major}.{sys.version_info.minor}{sys.abiflags}"
    config = _fake_config({"INSTSONAME": f"libpython{tag}.a", "LDLIBRARY": f"libpython{tag}.a",
                           "LIBDIR": str(tmp_path), "Py_ENABLE_SHARED": 0})
    with pytest.raises(FtlmError) as error:
        host_env.find_libpython(config, maps=str(tmp_path / "no-maps"), base_prefix=str(tmp_path))
    message = str(error.value)
    assert "statically linked" in message and "--enable-shared" in message and "native FMUs" in message
    assert "\n" not in message and str(tmp_path) in message


# ------------------------------------------------------------------ the C host
@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    return compile_host(HOST_SOURCE, tmp_path_factory.mktemp("c_host") / "fmi_host")


@pytest.fixture(scope="module")
def unpacked(built_fmu, tmp_path_factory):
    root = tmp_path_factory.mktemp("unpacked")
    return {model: unpack(built_fmu(model), root / model) for model in PYTHONFMU_MODELS}


def _controller_inputs(comp, with_references=True):
    return [(comp, *row) for row in controller_inputs(with_references)]


@needs_linux_cc
@pytest.mark.parametrize("model", PYTHONFMU_MODELS)
def test_c_host_steps_each_pythonfmu_fmu_bit_for_bit_like_fmpy(c_host, unpacked, model):
    scenario = model_scenario(unpacked[model])
    completed = run_host(c_host, scenario.argv())
    host = host_rows(completed)
    assert len(host) == scenario.steps + 1 and len(host[0]) == len(scenario.outputs) + 1
    assert host == scenario.replay_with_fmpy()
    # it really computed something: the outputs move
    assert any(a != b for a, b in zip(host[1][1:], host[-1][1:]))
    assert completed.stderr.rstrip().endswith("host: done")


@needs_linux_cc
def test_c_host_runs_the_reference_to_fixed_time_controller_chain_like_fmpy(c_host, unpacked):
    ref, ctrl = unpacked["Reference"], unpacked["FixedTimeController"]
    scenario = Scenario([ref, ctrl], [], _controller_inputs(1, with_references=False),
                        [(0, name, 1, name) for name in REFERENCES],
                        [(0, "theta1_ref"), (0, "dtheta2_ref")] + [(1, n) for n in ctrl.real_outputs()], steps=500)
    host = host_rows(run_host(c_host, scenario.argv()))
    assert host == scenario.replay_with_fmpy()
    tau1 = [row[3] for row in host]
    assert max(tau1) != min(tau1)


@needs_linux_cc
def test_failed_instantiation_reaches_the_hosts_logger_and_the_host_exits_with_its_own_status(
        c_host, built_fmu, tmp_path):
    # A slave module whose import fails, as when the FMU's Python has no numpy: pythonfmu reports
    # it only through the logger (the host passes loggingOn = fmi2True), then returns NULL.
    u = unpack(built_fmu("Reference"), tmp_path / "Reference")
    slave = u.directory / "resources" / "reference_slave.py"
    slave.write_text(slave.read_text() + "\nimport module_missing_for_this_test\n")
    completed = run_host(c_host, Scenario([u], [], [], [], [(0, "theta1_ref")], steps=1).argv())
    assert completed.returncode == 4, completed.stderr
    assert "[Reference] Fatal" in completed.stderr
    assert "No module named 'module_missing_for_this_test'" in completed.stderr
    assert "fmi2Instantiate returned NULL" in completed.stderr


# ------------------------------------------------------------------ exit
@needs_linux_cc
@pytest.mark.parametrize("model", PYTHONFMU_MODELS)
def test_c_host_exits_cleanly_after_loading_each_pythonfmu_fmu(c_host, unpacked, model):
    u = unpacked[model]
    base = Scenario([u], [], [], [], [(0, u.real_outputs()[0])], steps=10)
    variants = [(), (), ("--dlclose",), ("--no-free",)]
    if model == "FTLMPlant":  # the one that aborted in every run before the guard
        variants += [(), ()]
    for extra in variants:
        completed = run_host(c_host, base.argv(extra))
        assert completed.returncode == 0, f"{extra}: exit {completed.returncode}\n{completed.stderr[-2000:]}"
    zero = Scenario([u], [], [], [], [], steps=0)
    assert run_host(c_host, zero.argv()).returncode == 0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the guard is Linux-only")
def test_guard_registers_one_exit_handler_per_loaded_fmu_library(built_fmu, tmp_path):
    # In this (Python) process: every instance, reset and second FMU goes through the guard.
    from fmpy import extract

    from fmu_tools import OpenedFMU

    opened = [OpenedFMU(str(built_fmu(m)), unzip_dir=extract(str(built_fmu(m)), unzipdir=str(tmp_path / f"{m}{i}")))
              for i, m in enumerate(("Reference", "Reference", "FTLMPlant"))]
    try:
        opened[0].slave.reset()
        guard = sys.modules["pythonfmu_exit_guard"]  # the copy the FMUs' adapter_core imported
        for o, m in zip(opened, ("Reference", "Reference", "FTLMPlant")):
            binary = str(Path(o.unzip_dir) / "binaries" / "linux64" / f"{m}.so")
            assert list(guard._guarded.values()).count(binary) == 1, binary
        assert guard.guard_pythonfmu_exit() == []  # nothing new: no second handler
    finally:
        for o in opened:
            o.close()


@needs_linux_cc
@needs_valgrind
def test_valgrind_c_host_with_all_four_fmus_has_no_invalid_access(c_host, unpacked):
    ref, ctrl, psf, plant = (unpacked[m] for m in ("Reference", "FixedTimeController", "PSFController",
                                                     "FTLMPlant"))
    scenario = Scenario([ref, ctrl, psf, plant], [],
                        _controller_inputs(1, False) + _controller_inputs(2) + [(3, "tau1", 1.0, 0.0)],
                        [(0, name, 1, name) for name in REFERENCES], [(1, "tau1"), (2, "tau1"), (3, "theta1")],
                        steps=5)
    completed = run_host(c_host, scenario.argv(), valgrind=valgrind_command())
    assert completed.returncode == 0, completed.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in completed.stderr


@needs_linux_cc
@needs_valgrind
def test_valgrind_shows_pythonfmus_exit_defect_without_the_guard(c_host, built_fmu, tmp_path):
    # The control: the same FMU with the guard stubbed out reads freed memory at exit.
    u = unpack(built_fmu("FTLMPlant"), tmp_path / "unguarded", guard=False)
    completed = run_host(c_host, Scenario([u], [], [], [], [(0, "theta1")], steps=1).argv(),
                         valgrind=valgrind_command())
    assert completed.returncode != 0
    assert "Invalid read" in completed.stderr
    assert "finalizePythonInterpreter" in completed.stderr and "free'd" in completed.stderr


PYTHON_HOST = """
import sys
from fmpy import simulate_fmu
for path in sys.argv[1:]:
    simulate_fmu(path, stop_time=0.005, step_size=1e-3)
print("simulated", len(sys.argv) - 1)
"""


def _python_host(paths, valgrind=()):
    env = {**os.environ, "PYTHONMALLOC": "malloc"}  # valgrind sees every block (no pymalloc arenas)
    return subprocess.run([*valgrind, sys.executable, "-c", PYTHON_HOST, *map(str, paths)], env=env,
                          capture_output=True, text=True, timeout=600)


def test_python_host_exits_cleanly_after_simulate_fmu_on_each_fmu(built_fmu):
    paths = [built_fmu(m) for m in PYTHONFMU_MODELS]
    for _ in range(3):
        completed = _python_host(paths)
        assert completed.returncode == 0 and "simulated 4" in completed.stdout, completed.stderr[-2000:]


def _without_guard(fmu: Path, out: Path) -> Path:
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/pythonfmu_exit_guard.py":
                data = STUB_GUARD.encode()
            dst.writestr(item, data)
    return out


@needs_valgrind
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the guard and the defect are Linux-only")
def test_valgrind_python_host_invalid_read_at_exit_only_without_the_guard(built_fmu, tmp_path):
    # FTLMPlant, the FMU that made the C host abort (several FMUs in one process: the C host test)
    valgrind = valgrind_command()
    guarded = _python_host([built_fmu("FTLMPlant")], valgrind)
    assert guarded.returncode == 0 and "simulated 1" in guarded.stdout, guarded.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in guarded.stderr
    unguarded = _python_host([_without_guard(built_fmu("FTLMPlant"), tmp_path / "FTLMPlant.fmu")], valgrind)
    assert "simulated 1" in unguarded.stdout
    assert unguarded.returncode == 99 and "finalizePythonInterpreter" in unguarded.stderr
