"""Every native FMU's win64 and linux-aarch64 binaries, run on their platform by emulation,
against the linux64 run of the same scenario.

The C host of tests/c_host (fmi_host.c, fmi3_host.c) is cross-compiled with the FMUs'
toolchains (mingw-w64, aarch64 gcc) and run under wine64 and qemu-aarch64; it steps each
native FMU alone (FMI 2.0 and 3.0) and the all-native closed loop (ReferenceNative ->
FixedTimeControllerNative -> FTLMPlantNative, Gauss-Seidel, 1 ms, 20 s) and prints every
recorded output as a hex float. The rows must equal the linux64 host's bit for bit, except
where the FMU calls a C library function whose last bits differ between C libraries
(``LIBM_DIFFERENCES``): there each difference is measured and reported, and bounded.
Each test skips with one line when its cross compiler or emulator is missing.
"""
from __future__ import annotations

import os
import time

import numpy as np
import pytest

from c_host_tools import (C_HOST_DIR, EMULATED_PLATFORMS, LINUX_CC, Scenario, compile_native_host, controller_inputs,
                          host_rows, single, unpack)
from ftlm_native.build import CROSS_TARGETS, NATIVE_MODELS

TARGETS = {t.name: t for t in CROSS_TARGETS}
HOSTS = {2: C_HOST_DIR / "fmi_host.c", 3: C_HOST_DIR / "fmi3_host.c"}
SINGLE_STEPS = 2000          # 2 s at 1 ms per FMU alone
LOOP_STEPS = 20000           # 20 s at 1 ms, the closed loop
# (platform, model) -> the C library functions the model calls whose results differ between
# that platform's C library and linux64's glibc (measured by test_which_libm_functions_differ:
# mingw's msvcrt differs in all of them, aarch64's glibc in cbrt only). A pair listed here may
# differ, within the bound of _compare; every other pair must be bit-identical. The fixed-time
# controller calls no C library function but sqrt (exp, log1p and cbrt are our own,
# ftlm_native/common/ieee_math.h), so it is bit-identical everywhere and not listed; so is the
# closed loop (on win64 the plant's differences stay in outputs the loop does not read over 20 s).
LIBM_DIFFERENCES = {
    ("win64", "FTLMPlantNative"): ("sin", "cos", "exp", "expm1", "log", "tanh"),
    ("win64", "RigidArm2"): ("sin", "cos"),
    ("win64", "ReferenceNative"): ("sin", "cos", "exp"),
}
PROBE = C_HOST_DIR / "libm_probe.c"
PROBE_COLUMNS = ("exp", "log1p", "cbrt", "sin", "cos", "tanh", "expm1", "log", "sqrt")
PLATFORMS = [pytest.param(name, id=name) for name in EMULATED_PLATFORMS]


def _skip_unless_ready(name):
    if not LINUX_CC:
        pytest.skip("the linux64 reference run needs Linux and cc")
    missing = EMULATED_PLATFORMS[name].missing()
    if missing:
        pytest.skip(missing)


@pytest.fixture(scope="module")
def linux_hosts(tmp_path_factory):
    if not LINUX_CC:
        pytest.skip("the linux64 reference run needs Linux and cc")
    folder = tmp_path_factory.mktemp("linux-hosts")
    return {v: compile_native_host(source, folder / source.stem) for v, source in HOSTS.items()}


@pytest.fixture(scope="module")
def emulated_hosts(tmp_path_factory):
    """platform name -> FMI version -> the cross-compiled host (compiled on first use)."""
    folder = tmp_path_factory.mktemp("emulated-hosts")
    cache = {}

    def get(name, version):
        if (name, version) not in cache:
            cache[name, version] = EMULATED_PLATFORMS[name].compile(HOSTS[version], folder / f"{name}-{HOSTS[version].stem}")
        return cache[name, version]

    return get


@pytest.fixture(scope="module")
def unpacked_native(built_products, tmp_path_factory):
    folder = tmp_path_factory.mktemp("native-unpacked")
    return {(m, v): unpack(built_products[m if v == 2 else f"fmi3:{m}"], folder / f"{m}-fmi{v}")
            for m in NATIVE_MODELS for v in (2, 3)}


def native_scenario(u, steps=SINGLE_STEPS) -> Scenario:
    """One native FMU alone, every scalar real output recorded: the plants under ramped torques,
    the reference free-running, a controller on the slow ramps of c_host_tools.controller_inputs."""
    inputs = {"FTLMPlantNative": [("tau1", 3.0, -2.0), ("tau2", 2.0, 1.5)],
              "RigidArm2": [("torque1", 3.0, -1.0), ("torque2", -2.0, 1.5)],
              "ReferenceNative": []}.get(u.model, controller_inputs())
    return single(u, [], inputs, u.real_outputs(), steps=steps)


def closed_loop(reference, controller, plant, steps=LOOP_STEPS) -> Scenario:
    """Reference -> FixedTimeControllerNative -> FTLMPlantNative at the FMUs' defaults, Gauss-Seidel:
    at each t_k the controller gets the reference and the plant's measurements of t_k, the plant
    gets the torque computed from them, then all three step (the order of ftlm_cosim's default)."""
    links = [(0, name, 1, name) for name in ("theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref",
                                             "ddtheta1_ref", "ddtheta2_ref")]
    links += [(2, name, 1, name) for name in ("theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2",
                                              "dalpha1", "dalpha2")]
    links += [(1, "tau1", 2, "tau1"), (1, "tau2", 2, "tau2")]
    outputs = [(2, n) for n in ("theta1", "theta2", "alpha1", "alpha2")]
    outputs += [(1, "tau1"), (1, "tau2"), (0, "theta1_ref"), (0, "theta2_ref")]
    return Scenario([reference, controller, plant], [], [], links, outputs, steps=steps)


def _library_on(name, fmi_version):
    target = TARGETS[name]
    platform = EMULATED_PLATFORMS[name]

    def library(u):
        return platform.path(u.directory / "binaries" / target.folder(fmi_version) / f"{u.model}{target.extension}")

    return library


def _run_both(name, version, scenario, linux_hosts, emulated_hosts, env):
    """(linux64 rows, emulated rows, emulated wall time in s) of ``scenario``."""
    import subprocess

    linux = host_rows(subprocess.run([str(linux_hosts[version]), *scenario.argv()], capture_output=True, text=True,
                                     timeout=600))
    platform = EMULATED_PLATFORMS[name]
    start = time.perf_counter()
    completed = platform.run(emulated_hosts(name, version), scenario.argv(library=_library_on(name, version)), env)
    seconds = time.perf_counter() - start
    return np.array(linux), np.array(host_rows(completed)), seconds


def _compare(name, what, linux, emulated, names, seconds, bound=1e-6):
    """Assert the emulated rows equal the linux64 rows bit for bit or, for a pair of
    LIBM_DIFFERENCES, differ by at most ``bound`` relative to each output's range; print one line
    saying which, and where and how much they differ. Returns the rows' difference."""
    assert emulated.shape == linux.shape, (name, what)
    assert np.isfinite(emulated).all()
    assert np.array_equal(emulated[:, 0], linux[:, 0])           # the same communication points
    same = emulated.view(np.uint64) == linux.view(np.uint64)     # bit for bit (-0.0 is not 0.0)
    label = f"{name} {what}: {len(linux)} rows in {seconds:.1f} s (load {os.getloadavg()[0]:.1f})"
    diff = np.abs(emulated - linux)
    if same.all():
        print(f"\n{label}: bit-identical to linux64")
        return diff
    functions = LIBM_DIFFERENCES.get((name, what.split(" FMI")[0]))
    rows, cols = np.nonzero(~same)
    scale = np.maximum(np.abs(linux).max(axis=0), 1e-300)
    worst = int(np.argmax((diff / scale).max(axis=0)))
    at = "; ".join(f"{diff[linux[:, 0] <= t, worst].max():.2g} by t = {t:g} s"
                   for t in (1.0, 5.0, linux[-1, 0]) if t <= linux[-1, 0])
    detail = (f"first difference at t = {linux[rows[0], 0]:.3f} s in {names[cols[0]]}; "
              f"{len(set(cols))} of {len(names) - 1} outputs differ; the most in {names[worst]} "
              f"(range {scale[worst]:.3g}): {at}")
    print(f"\n{label}: differs from linux64 ({', '.join(functions or ('?',))}): {detail}")
    assert functions is not None, f"{name} {what} differs from linux64 and calls no C library function that does there: {detail}"
    assert (diff / scale).max() <= bound, detail
    return diff


@pytest.mark.parametrize("model", NATIVE_MODELS)
@pytest.mark.parametrize("version", [2, 3], ids=["FMI2", "FMI3"])
@pytest.mark.parametrize("name", PLATFORMS)
def test_each_native_fmu_on_its_platform_gives_the_linux64_floats(request, name, version, model, linux_hosts,
                                                                   emulated_hosts, unpacked_native):
    _skip_unless_ready(name)
    env = request.getfixturevalue("wine_prefix") if name == "win64" else dict(os.environ)
    u = unpacked_native[model, version]
    scenario = native_scenario(u)
    linux, emulated, seconds = _run_both(name, version, scenario, linux_hosts, emulated_hosts, env)
    _compare(name, f"{model} FMI{version}", linux, emulated, ["t"] + [n for _, n in scenario.outputs], seconds)


@pytest.mark.parametrize("version", [2, 3], ids=["FMI2", "FMI3"])
@pytest.mark.parametrize("name", PLATFORMS)
def test_the_native_closed_loop_on_its_platform_gives_the_linux64_floats(request, name, version, linux_hosts,
                                                                          emulated_hosts, unpacked_native):
    _skip_unless_ready(name)
    env = request.getfixturevalue("wine_prefix") if name == "win64" else dict(os.environ)
    scenario = closed_loop(*(unpacked_native[m, version] for m in
                             ("ReferenceNative", "FixedTimeControllerNative", "FTLMPlantNative")))
    linux, emulated, seconds = _run_both(name, version, scenario, linux_hosts, emulated_hosts, env)
    assert linux[-1, 0] == pytest.approx(20.0) and np.abs(linux[:, 1]).max() > 0.1   # it ran and moved
    # The loop at the FMUs' defaults (the paper's law as written) is chaotic (docs/ssp.md): a
    # last-bit difference grows to the size of the signals. So beyond bit-identity the bound is on
    # what the run does, not on its samples: the same peak tracking error, motion and torque.
    _compare(name, f"closed loop FMI{version}", linux, emulated, ["t"] + [n for _, n in scenario.outputs], seconds,
             bound=np.inf)
    summaries = [_loop_summary(run) for run in (linux, emulated)]
    for label, summary in zip(("linux64", name), summaries):
        print(f"  {label}: " + ", ".join(f"{k} {v:.4g}" for k, v in summary.items()))
    for key, value in summaries[0].items():
        assert summaries[1][key] == pytest.approx(value, rel=0.02), key


def _loop_summary(run):
    """What the closed loop does, per joint: max and RMS tracking error (rad), max deflection
    (rad), RMS torque (N m). Columns: t, theta1, theta2, alpha1, alpha2, tau1, tau2, refs."""
    summary = {}
    for j in (1, 2):
        error = run[:, j] - run[:, 6 + j]
        summary[f"max|e{j}|"] = np.abs(error).max()
        summary[f"rms e{j}"] = np.sqrt(np.mean(error ** 2))
        summary[f"max|alpha{j}|"] = np.abs(run[:, 2 + j]).max()
        summary[f"rms tau{j}"] = np.sqrt(np.mean(run[:, 4 + j] ** 2))
    return summary


@pytest.mark.parametrize("name", PLATFORMS)
def test_which_libm_functions_differ(request, name, tmp_path, emulated_hosts):
    """The C library functions the native FMUs call, on the same 20000 arguments on linux64 and on
    the emulated platform: how many results differ and by how many ulp. sqrt, correctly rounded
    by IEEE 754, must agree everywhere; every function LIBM_DIFFERENCES blames must differ here."""
    import subprocess

    from c_host_tools import host_compile_command

    _skip_unless_ready(name)
    env = request.getfixturevalue("wine_prefix") if name == "win64" else dict(os.environ)
    exe = tmp_path / "libm_probe"
    subprocess.run(host_compile_command("cc", PROBE, exe, ["-lm"]), check=True, capture_output=True)
    linux = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split("\n")
    platform = EMULATED_PLATFORMS[name]
    probe = platform.compile(PROBE, tmp_path / f"libm_probe-{name}", ["-lm"] if name != "win64" else [])
    completed = platform.run(probe, [], env)
    assert completed.returncode == 0, completed.stderr[-2000:]
    emulated = completed.stdout.replace("\r", "").split("\n")
    assert len(linux) == len(emulated) == 20001
    a = np.array([[int(x, 16) for x in line.split()] for line in linux if line], dtype=np.uint64)
    b = np.array([[int(x, 16) for x in line.split()] for line in emulated if line], dtype=np.uint64)
    # the results' signs agree: the distance of their bit patterns is their distance in ulp
    ulps = np.where(a > b, a - b, b - a)
    counts = {f: int((ulps[:, j] != 0).sum()) for j, f in enumerate(PROBE_COLUMNS)}
    print(f"\n{name} against linux64, results that differ of 20000: " +
          ", ".join(f"{f} {counts[f]} (max {ulps[:, j].max()} ulp)" for j, f in enumerate(PROBE_COLUMNS)))
    assert counts["sqrt"] == 0
    blamed = {f for (platform_name, _), functions in LIBM_DIFFERENCES.items() if platform_name == name
              for f in functions}
    assert blamed <= set(PROBE_COLUMNS) and [f for f in sorted(blamed) if counts[f] == 0] == []


@pytest.mark.parametrize("version", [2, 3], ids=["FMI2", "FMI3"])
@pytest.mark.parametrize("name", PLATFORMS)
def test_bad_input_on_its_platform_is_an_error_status_and_a_log_line(request, name, version, emulated_hosts,
                                                                      unpacked_native):
    # the Windows DLL formats its messages with msvcrt's printf, not glibc's: the line must still name the input
    _skip_unless_ready(name)
    env = request.getfixturevalue("wine_prefix") if name == "win64" else dict(os.environ)
    u = unpacked_native["FTLMPlantNative", version]
    scenario = single(u, [], [("tau1", 0.5, 0.0), ("tau2", float("nan"), 0.0)], ["theta1"], steps=3)
    completed = EMULATED_PLATFORMS[name].run(emulated_hosts(name, version),
                                             scenario.argv(library=_library_on(name, version)), env)
    assert completed.returncode == 6, completed.stderr[-2000:]           # the step failed ...
    assert "non-finite input tau2" in completed.stderr                   # ... and the FMU said why
    assert f"fmi{version}DoStep at t = 0 returned Error" in completed.stderr
