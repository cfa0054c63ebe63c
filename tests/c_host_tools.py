"""The C hosts of tests/c_host (fmi_host.c, fmi3_host.c) from the tests (test helper).

What tests/test_host_env.py (FMI 2.0) and tests/test_fmi3_host.py (FMI 3.0) share:
compiling a host, unpacking an FMU (optionally with its exit guard stubbed out),
a scenario (what a host is told to do, and the same calls through fmpy), running a
host after ``eval "$(ftlm host-env)"`` in an environment with nothing of this
Python, reading its hex-float rows, the controllers' test inputs and valgrind's
command line.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
C_HOST_DIR = ROOT / "tests" / "c_host"
SUPPRESSIONS = C_HOST_DIR / "valgrind.supp"
LINUX_CC = sys.platform.startswith("linux") and shutil.which("cc") is not None
needs_linux_cc = pytest.mark.skipif(not LINUX_CC, reason="the C host needs Linux and cc")
needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None,
                                    reason="valgrind is not installed: the exit tests above still ran")
# The host's environment before `eval "$(ftlm host-env)"`: nothing of this Python.
BARE_ENV = {"PATH": "/usr/bin:/bin", "LC_ALL": "C"}
STUB_GUARD = "def guard_pythonfmu_exit():\n    return []  # test: pythonfmu's exit order left as it is\n"
# the controllers' inputs in the host scenarios
MEASURED = ("theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2")
REFERENCES = ("theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref")


def compile_host(source: Path, exe: Path) -> Path:
    """Compile the C host ``source`` to ``exe`` against fmpy's FMI headers; skip the test where
    no non-Python host can load a pythonfmu FMU (no Linux cc, no libpython to preload)."""
    if not LINUX_CC:
        pytest.skip("the C host needs Linux and cc")
    from ftlm import host_env
    from ftlm_io.errors import FtlmError

    try:
        host_env.host_environment()
    except FtlmError as error:  # e.g. a statically linked Python: no libpython to preload
        pytest.skip(f"no non-Python host can load pythonfmu FMUs with this Python: {error}")
    subprocess.run(host_compile_command("cc", source, exe, ["-ldl"]), check=True, capture_output=True)
    return exe


def compile_native_host(source: Path, exe: Path) -> Path:
    """The C host ``source`` compiled with cc for this machine, for the native FMUs (they need
    no libpython: no host-env check)."""
    subprocess.run(host_compile_command("cc", source, exe, ["-ldl"]), check=True, capture_output=True)
    return exe


def host_compile_command(compiler, source: Path, exe: Path, extra=()):
    """The command that compiles the C host ``source`` to ``exe`` with ``compiler`` (cc or a cross
    compiler) against fmpy's FMI headers; ``extra``: the platform's flags and libraries."""
    import fmpy

    return [compiler, "-std=c99", "-O1", "-ffp-contract=off", "-Wall", "-Werror", "-I",
            str(Path(fmpy.__file__).parent / "c-code"), str(source), "-o", str(exe), *extra]


@dataclass(frozen=True)
class EmulatedPlatform:
    """A platform whose binaries run here by emulation: the C host cross-compiled with the
    native FMUs' toolchain (``ftlm_native.build.CROSS_TARGETS``), run under wine or qemu."""

    name: str              # the ftlm_native.build.Target name
    compiler: str
    flags: tuple           # for the host: libraries, stdio
    exe_suffix: str
    emulator_name: str     # what the user installs (the skip line names it)
    emulator: str | None   # the emulator's command, None when it is not installed
    emulator_args: tuple = ()
    windows_paths: bool = False   # the host is given Z:\... paths (wine maps Z: to /)

    def missing(self):
        """Why the host cannot run here (one line), or None."""
        absent = [tool for tool, found in ((self.compiler, shutil.which(self.compiler)),
                                           (self.emulator_name, self.emulator)) if not found]
        return f"{self.name}: not installed: {', '.join(absent)}" if absent else None

    def path(self, path) -> str:
        """``path`` as the emulated host opens it."""
        return "Z:" + str(path).replace("/", "\\") if self.windows_paths else str(path)

    def compile(self, source: Path, exe_stem: Path, extra=()) -> Path:
        exe = exe_stem.with_name(exe_stem.name + self.exe_suffix)
        subprocess.run(host_compile_command(self.compiler, source, exe, [*self.flags, *extra]), check=True,
                       capture_output=True)
        return exe

    def run(self, exe: Path, argv, env, timeout=600):
        return self.run_command([str(exe), *argv], env, timeout)

    def run_command(self, command, env, timeout=600):
        """``command`` (a program of this platform and its arguments) under the emulator.

        Its output goes through files, not pipes: wine's service processes, started by the first
        program of a wineserver and living as long as it does, inherit the program's output and
        would hold a pipe open (reading to its end would wait for them)."""
        import tempfile

        with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
            done = subprocess.run([self.emulator, *self.emulator_args, *command], env=env, stdout=out, stderr=err,
                                  timeout=timeout)
            out.seek(0)
            err.seek(0)
            return subprocess.CompletedProcess(done.args, done.returncode,
                                               out.read().decode("utf-8", "replace"),
                                               err.read().decode("utf-8", "replace"))


def _wine():
    found = shutil.which("wine64")
    if found:
        return found
    # Debian's wine64 package without its recommended `wine` launcher package
    return "/usr/lib/wine/wine64" if Path("/usr/lib/wine/wine64").is_file() else None


def wineserver():
    """wine's server, or None (then each wine start starts and stops its own)."""
    found = shutil.which("wineserver")
    return found or next((str(p) for p in (Path("/usr/lib/wine/wineserver64"), Path("/usr/lib/wine/wineserver"))
                          if p.is_file()), None)


AARCH64_SYSROOT = Path("/usr/aarch64-linux-gnu")
EMULATED_PLATFORMS = {
    # mingw's own printf and strtod, as C99 says (msvcrt's predate C99's %a and hex floats)
    "win64": EmulatedPlatform("win64", "x86_64-w64-mingw32-gcc", ("-D__USE_MINGW_ANSI_STDIO=1",), ".exe", "wine64",
                              _wine(), windows_paths=True),
    # a dynamic host (it loads the FMU with dlopen): qemu takes the loader and glibc from the sysroot
    "linux-aarch64": EmulatedPlatform("linux-aarch64", "aarch64-linux-gnu-gcc", ("-ldl",), "",
                                      f"qemu-aarch64 with {AARCH64_SYSROOT}",
                                      shutil.which("qemu-aarch64") if AARCH64_SYSROOT.is_dir() else None,
                                      ("-L", str(AARCH64_SYSROOT))),
}


@dataclass
class Unpacked:
    """An unzipped FMU as a C host loads it: ``-c MODEL LIBRARY GUID RESOURCES``."""

    model: str
    directory: Path
    guid: str        # the GUID (FMI 2.0) or instantiationToken (FMI 3.0): fmpy's ModelDescription.guid
    library: Path
    resources: str   # the resource location: a file URI (FMI 2.0), a path ending in "/" (FMI 3.0)
    variables: dict  # name -> fmpy ModelVariable
    fmi_version: int

    def vr(self, name):
        return self.variables[name].valueReference

    def real_outputs(self):
        """The scalar Real (FMI 2.0) / Float64 (FMI 3.0) outputs: what a host records."""
        return [n for n, v in self.variables.items()
                if v.causality == "output" and v.type in ("Real", "Float64") and not v.dimensions]


def unpack(fmu: Path, directory: Path, guard=True) -> Unpacked:
    """Unzip ``fmu`` (FMI 2.0 or 3.0) into a fresh ``directory``; ``guard=False``: with
    pythonfmu_exit_guard.py stubbed out."""
    import fmpy
    from fmpy import read_model_description

    shutil.rmtree(directory, ignore_errors=True)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(directory)
    if not guard:
        (directory / "resources" / "pythonfmu_exit_guard.py").write_text(STUB_GUARD)
    md = read_model_description(str(fmu))
    identifier = md.coSimulation.modelIdentifier
    if md.fmiVersion.startswith("3."):
        platform, resources = fmpy.platform_tuple, str(directory / "resources") + "/"
    else:
        platform, resources = fmpy.platform, (directory / "resources").as_uri()
    return Unpacked(identifier, directory, md.guid,
                    directory / "binaries" / platform / f"{identifier}{fmpy.sharedLibraryExtension}",
                    resources, {v.name: v for v in md.modelVariables}, int(md.fmiVersion[0]))


@dataclass
class Scenario:
    """What a C host does (and the fmpy replay repeats): components, inputs, links, recorded outputs."""

    components: list  # Unpacked, all of one FMI version (the host's)
    parameters: list  # (comp, name, value)
    inputs: list  # (comp, name, base, slope): input = base + slope * t
    links: list  # (src comp, output, dst comp, input)
    outputs: list  # (comp, name)
    steps: int = 200
    h: float = 1e-3

    def argv(self, extra=(), library=None):
        """The host's arguments; ``library(u)``: the library argument of component ``u`` (by
        default ``u.library``)."""
        c = self.components
        argv = [str(self.steps), repr(self.h)]
        for u in c:
            argv += ["-c", u.model, library(u) if library else str(u.library), u.guid, u.resources]
        for i, name, value in self.parameters:
            argv += ["-p", str(i), str(c[i].vr(name)), repr(value)]
        for i, name, base, slope in self.inputs:
            argv += ["-i", str(i), str(c[i].vr(name)), repr(base), repr(slope)]
        for s, out, d, inp in self.links:
            argv += ["-l", str(s), str(c[s].vr(out)), str(d), str(c[d].vr(inp))]
        for i, name in self.outputs:
            argv += ["-o", str(i), str(c[i].vr(name))]
        return argv + list(extra)

    def replay_with_fmpy(self):
        """The same calls in the same order through fmpy, in this (Python) process."""
        slaves = []
        try:
            for u in self.components:
                s = _FmpyComponent(u)
                slaves.append(s)
                s.enter_initialization()
            for i, name, value in self.parameters:
                slaves[i].set(name, value)
            for s in slaves:
                s.slave.exitInitializationMode()
            rows = []
            for k in range(self.steps + 1):
                t = k * self.h
                for src, out, dst, inp in self.links:
                    slaves[dst].set(inp, slaves[src].get(out))
                for i, name, base, slope in self.inputs:
                    slaves[i].set(name, base + slope * t)
                rows.append([t] + [slaves[i].get(name) for i, name in self.outputs])
                if k < self.steps:
                    for s in slaves:
                        s.slave.doStep(t, self.h)  # raises unless OK
            return rows
        finally:
            for s in slaves:
                s.slave.terminate()
                s.slave.freeInstance()


def single(u: Unpacked, parameters, inputs, outputs, steps=200) -> Scenario:
    """The scenario of the one FMU ``u``: parameters (name, value), inputs (name, base, slope),
    recorded outputs (names)."""
    return Scenario([u], [(0, *p) for p in parameters], [(0, *i) for i in inputs], [],
                    [(0, name) for name in outputs], steps=steps)



def model_scenario(u: Unpacked) -> Scenario:
    """One of our pythonfmu FMUs stepped alone, with every scalar real output recorded: the plant
    under ramped torques, the reference for 300 steps, a controller with one gain changed on the
    controller inputs above."""
    if u.model == "FTLMPlant":
        return single(u, [("m_payload", 0.1)], [("tau1", 3.0, -2.0), ("tau2", 2.0, 1.5)], u.real_outputs())
    if u.model == "Reference":
        return single(u, [], [], u.real_outputs(), steps=300)
    gain = [("K11_1", 12.5)] if u.model == "FixedTimeController" else [("K1_1", 30.0)]
    return single(u, gain, controller_inputs(), u.real_outputs())

class _FmpyComponent:
    """An FMU through fmpy with the calls the C hosts make: instantiated with logging on,
    a real variable set and got one at a time."""

    def __init__(self, u: Unpacked):
        if u.fmi_version == 3:
            from fmpy.fmi3 import FMU3Slave as Slave
        else:
            from fmpy.fmi2 import FMU2Slave as Slave
        self.u = u
        self.slave = Slave(guid=u.guid, unzipDirectory=str(u.directory), modelIdentifier=u.model,
                           instanceName=u.model)
        self.slave.instantiate(loggingOn=True)

    def enter_initialization(self):
        if self.u.fmi_version == 3:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()

    def set(self, name, value):
        setter = self.slave.setFloat64 if self.u.fmi_version == 3 else self.slave.setReal
        setter([self.u.vr(name)], [value])

    def get(self, name):
        getter = self.slave.getFloat64 if self.u.fmi_version == 3 else self.slave.getReal
        return getter([self.u.vr(name)])[0]


def controller_inputs(with_references=True):
    """(input, base, slope) rows, input = base + slope * t, of a controller in a host scenario:
    a slow ramp away from a moving target, well inside the barrier (k_b = 0.6 rad)."""
    rows = [(name, 0.01 * (j + 1), 0.05 * (-1) ** j) for j, name in enumerate(MEASURED)]
    if with_references:
        rows += [(name, 0.2 / (j + 1), 0.1) for j, name in enumerate(REFERENCES)]
    return rows


def run_host(c_host, argv, valgrind=(), timeout=300):
    """Run the C host in BARE_ENV after `eval "$(ftlm host-env)"`, as a user of another tool would."""
    script = 'lines="$("$0" -m ftlm.cli host-env)" || exit 97; eval "$lines" && exec "$@"'
    return subprocess.run(["sh", "-c", script, sys.executable, *valgrind, str(c_host), *argv], env=BARE_ENV,
                          capture_output=True, text=True, timeout=timeout)


def host_rows(completed):
    """The host's printed rows (t and the recorded outputs, hex floats) as floats; it must have exited 0."""
    assert completed.returncode == 0, f"exit {completed.returncode}\n{completed.stderr[-3000:]}"
    return [[float.fromhex(x) for x in line.split()] for line in completed.stdout.splitlines()]


def valgrind_command():
    # Invalid reads, writes and frees only: undefined-value tracking would double the time, and
    # CPython itself trips it (int.from_bytes of os.urandom data).
    return ["valgrind", "--error-exitcode=99", "--undef-value-errors=no", f"--suppressions={SUPPRESSIONS}"]


def compile_native_host(source: Path, exe: Path) -> Path:
    """Compile a C host of native FMUs only (no Python to preload), e.g. state_probe.c, against
    fmpy's FMI 2.0 and 3.0 headers; skip where there is no Linux cc."""
    if not LINUX_CC:
        pytest.skip("the C host needs Linux and cc")
    import fmpy

    subprocess.run(["cc", "-std=c99", "-O1", "-Wall", "-Werror", "-I", str(Path(fmpy.__file__).parent / "c-code"),
                    str(source), "-o", str(exe), "-ldl"], check=True, capture_output=True)
    return exe
