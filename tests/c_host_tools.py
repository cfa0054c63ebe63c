"""The C hosts of tests/c_host (fmi_host.c, fmi3_host.c) from the tests (test helper).

What tests/test_host_env.py (FMI 2.0) and tests/test_fmi3_host.py (FMI 3.0) share:
compiling a host, unpacking an FMU (optionally with its exit guard stubbed out),
running a host after ``eval "$(ftlm host-env)"`` in an environment with nothing of
this Python, reading its hex-float rows, the controllers' test inputs and valgrind's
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
    import fmpy

    subprocess.run(["cc", "-std=c99", "-O1", "-ffp-contract=off", "-Wall", "-Werror", "-I",
                    str(Path(fmpy.__file__).parent / "c-code"), str(source), "-o", str(exe), "-ldl"],
                   check=True, capture_output=True)
    return exe


@dataclass
class Unpacked:
    """An unzipped FMU as a C host loads it: ``-c MODEL LIBRARY GUID RESOURCES``."""

    model: str
    directory: Path
    guid: str        # the GUID (FMI 2.0) or instantiationToken (FMI 3.0): fmpy's ModelDescription.guid
    library: Path
    resources: str   # the resource location: a file URI (FMI 2.0), a path ending in "/" (FMI 3.0)
    variables: dict  # name -> fmpy ModelVariable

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
                    resources, {v.name: v for v in md.modelVariables})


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
