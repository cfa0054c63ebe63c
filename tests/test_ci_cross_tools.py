""".ci/cross-tools, the CI step that installs the cross compilers and emulators: it installs only
what is missing, does nothing when all is there, and fails when the installation does. Run with
stand-ins for dpkg-query, apt-get and id that record their calls (nothing is installed)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / ".ci" / "cross-tools"
PACKAGES = ("gcc-mingw-w64-x86-64", "wine64", "gcc-aarch64-linux-gnu", "libc6-dev-arm64-cross", "qemu-user")


def _run(tmp_path, installed, apt_status=0):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "calls"
    stubs = {
        # dpkg-query -W -f=... PACKAGE: "install ok installed" for the installed ones, else exit 1
        "dpkg-query": "case \" $INSTALLED \" in *\" ${@: -1} \"*) printf 'install ok installed';; *) exit 1;; esac",
        "apt-get": f'echo "apt-get $*" >> {log}; exit {apt_status}',
        "id": "echo 0",
    }
    for name, body in stubs.items():
        (bin_dir / name).write_text(f"#!/bin/bash\n{body}\n")
        (bin_dir / name).chmod(0o755)
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "INSTALLED": " ".join(installed)}
    done = subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True, timeout=60)
    return done, (log.read_text().splitlines() if log.exists() else [])


def test_nothing_is_done_when_every_package_is_installed(tmp_path):
    done, calls = _run(tmp_path, PACKAGES)
    assert done.returncode == 0 and calls == [] and done.stderr == ""


def test_only_the_missing_packages_are_installed(tmp_path):
    done, calls = _run(tmp_path, [p for p in PACKAGES if p not in ("wine64", "qemu-user")])
    assert done.returncode == 0, done.stderr
    assert calls == ["apt-get update -qq",
                     "apt-get install -y -qq --no-install-recommends wine64 qemu-user"]
    assert done.stderr.strip() == "ci: installing wine64 qemu-user"


@pytest.mark.parametrize("installed", [(), ("wine64",)])
def test_a_failed_installation_fails_the_step(tmp_path, installed):
    done, calls = _run(tmp_path, installed, apt_status=100)
    assert done.returncode == 1 and calls == ["apt-get update -qq"]
    assert done.stderr.strip().splitlines()[-1].startswith("ci: cannot install gcc-mingw-w64-x86-64")


def test_ci_runs_the_step_before_the_tests():
    ci = (ROOT / ".ci" / "run").read_text()
    assert ".ci/cross-tools || exit 1" in ci
    assert ci.index(".ci/cross-tools") < ci.index("python -m pytest")
