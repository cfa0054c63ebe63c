"""The release artefacts work the way users install Python tools.

From a copy of the working tree (what git tracks plus new files it does not
ignore) ``python -m build`` writes the sdist and, from the sdist, the wheel,
exactly as a release is built. The wheel is installed with pip into a
throwaway venv whose only link to the test environment is a ``.pth`` line
naming the test venv's site-packages, for the dependencies: ``.pth`` files of
that folder are not run, so the test venv's editable install of this checkout
is not active there, and every command runs in an empty folder. Each test
first checks that our packages come from the throwaway venv, then runs what a
user runs: ``ftlm build``, ``run``, ``compare``, ``sweep``, ``bench``.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from session_cache import shared_paths

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"ftlm", "ftlm_batch", "ftlm_cosim", "ssp", "ftlm_io", "ftlm_native", "ftlm_analysis", "fmu_src",
            "ftlm_plant", "ftlm_controller"}
# folders of a checkout that are never part of a release
NOT_SOURCES = {".git", ".venv", "build", "results", "dist", "__pycache__", ".pytest_cache", ".hypothesis"}
TIMEOUT = 300


def _project_version() -> str:
    from ftlm_io.version import version  # in this process: the checkout's pyproject.toml

    return version()


def _source_files() -> list[str]:
    """The working tree's files that a commit of it would hold."""
    if (ROOT / ".git").exists() and shutil.which("git"):
        out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                             cwd=ROOT, capture_output=True, check=True).stdout.decode()
        return sorted(p for p in out.split("\0") if p and (ROOT / p).is_file())
    files = []  # an unpacked archive without git: everything but environments and outputs
    for path in ROOT.rglob("*"):
        rel = path.relative_to(ROOT)
        if path.is_file() and not NOT_SOURCES & set(rel.parts) and not any(
                p.endswith(".egg-info") for p in rel.parts) and path.suffix != ".pyc":
            files.append(rel.as_posix())
    return sorted(files)


def _build_release(base: Path) -> dict[str, Path]:
    src = base / "src"
    for rel in _source_files():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, src / rel)
    out = base / "dist"
    proc = subprocess.run([sys.executable, "-m", "build", "--outdir", str(out), str(src)],
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (sdist,), (wheel,) = sorted(out.glob("*.tar.gz")), sorted(out.glob("*.whl"))
    (out / "build.log").write_text(proc.stdout + proc.stderr)
    return {"sdist": sdist, "wheel": wheel}


@pytest.fixture(scope="module")
def dist(tmp_path_factory):
    """(sdist, wheel) built by ``python -m build`` from a copy of the working tree, once per session
    for every xdist worker; the build's output is kept beside them as build.log."""
    import importlib.util

    if importlib.util.find_spec("build") is None:
        pytest.fail("the test extras include `build`: pip install -e '.[test]'")
    release = shared_paths(tmp_path_factory, "release", _build_release)
    return release["sdist"], release["wheel"]


class Venv:
    def __init__(self, root: Path, work: Path):
        self.root, self.work = root, work
        self.bin = root / "bin"
        self.python = self.bin / "python"
        self.env = {k: v for k, v in os.environ.items()
                    if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV")}
        self.env.update(PATH=f"{self.bin}{os.pathsep}{os.environ.get('PATH', '')}", PYTHONNOUSERSITE="1",
                        VIRTUAL_ENV=str(root))

    def run(self, *cmd, env=None, cwd=None):
        proc = subprocess.run(list(cmd), cwd=cwd or self.work, env=env or self.env, capture_output=True,
                              text=True, timeout=TIMEOUT)
        assert proc.returncode == 0, f"{' '.join(map(str, cmd))}: exit {proc.returncode}\n{proc.stdout[-3000:]}\n" \
                                     f"{proc.stderr[-3000:]}"
        return proc

    def ftlm(self, *args, **kw):
        return self.run(str(self.bin / "ftlm"), *args, **kw)


@pytest.fixture(scope="module")
def venv(dist, tmp_path_factory):
    """A fresh venv with the wheel installed (pip, no dependencies); the test venv's
    site-packages on its path for numpy, fmpy, pythonfmu, ..."""
    _sdist, wheel = dist
    base = tmp_path_factory.mktemp("venv")
    root, work = base / "venv", base / "work"
    work.mkdir()
    subprocess.run([sys.executable, "-m", "venv", str(root)], check=True, timeout=TIMEOUT)
    env = Venv(root, work)
    site = env.run(str(env.python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip()
    # every site folder of this process, in its order (a venv, or system site-packages)
    deps = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages") and Path(p).is_dir()]
    Path(site, "_ftlm_test_dependencies.pth").write_text("".join(f"{d}\n" for d in dict.fromkeys(deps)))
    env.run(str(env.python), "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", str(wheel))
    return env


def _members(wheel: Path) -> list[str]:
    with zipfile.ZipFile(wheel) as zf:
        return [n for n in zf.namelist() if not n.endswith("/")]


def _compiled(names) -> list[str]:
    """The compiled stepping loop among ``names`` (ftlm_cosim/_stepping.<python tag>-<platform>.so)."""
    return [n for n in names if n.startswith("ftlm_cosim/_stepping.") and not n.endswith(".c")]


def test_wheel_is_platform_specific_with_the_compiled_stepping_loop(dist):
    """The master's stepping loop is C (ftlm_cosim/stepping.c), compiled when the wheel is built:
    the wheel is for this Python and platform, not py3-none-any."""
    import sysconfig

    _sdist, wheel = dist
    python_tag, abi_tag, platform_tag = wheel.name[:-len(".whl")].split("-")[-3:]
    assert python_tag == f"cp{sys.version_info[0]}{sys.version_info[1]}" and abi_tag == python_tag
    assert platform_tag == sysconfig.get_platform().replace("-", "_").replace(".", "_")
    assert _compiled(_members(wheel)) == [f"ftlm_cosim/_stepping{sysconfig.get_config_var('EXT_SUFFIX')}"]


def test_wheel_holds_our_packages_with_their_data_and_no_tests(dist):
    _sdist, wheel = dist
    names = _members(wheel)
    tops = {n.split("/")[0] for n in names}
    version = _project_version()
    assert tops == PACKAGES | {f"ftlm-{version}.dist-info"}, sorted(tops)
    # every file of our package folders ships (code and data: C sources, headers, model
    # descriptions, example specs), and the compiled stepping loop built from one of them;
    # a file the wheel lacks would be missing at run time
    shipped = {n for n in names if n.split("/")[0] in PACKAGES} - set(_compiled(names))
    in_tree = {f for f in _source_files() if f.split("/")[0] in PACKAGES}
    assert shipped == in_tree, {"missing from the wheel": sorted(in_tree - shipped),
                                "not in the tree": sorted(shipped - in_tree)}
    assert "ftlm_cosim/stepping.c" in names
    from ftlm_native.build import NATIVE_MODELS

    for model in NATIVE_MODELS:
        for part in ("modelDescription.xml", f"sources/{model}.c", "sources/variables.h"):
            assert f"ftlm_native/{model}/{part}" in names
    assert {f"ftlm_native/common/{h}" for h in ("fmi2_slave.h", "fmi3_slave.h", "slave_common.h")} <= set(names)
    assert "ftlm/examples/sweep_robustness.toml" in names


def test_sdist_holds_the_same_sources_and_no_tests(dist):
    sdist, wheel = dist
    with tarfile.open(sdist) as tf:
        names = [m.name.split("/", 1)[1] for m in tf.getmembers() if m.isfile()]
    assert not [n for n in names if n.startswith("tests/")]
    assert {"pyproject.toml", "setup.py", "README.md"} <= set(names)
    # the sources, not the compiled loop (built from ftlm_cosim/stepping.c at install)
    assert not _compiled(names) and "ftlm_cosim/stepping.c" in names
    members = _members(wheel)
    assert {n for n in names if n.split("/")[0] in PACKAGES} == {n for n in members if n.split("/")[0] in PACKAGES
                                                                  } - set(_compiled(members))



def test_wheel_and_sdist_carry_the_mit_license_as_spdx_metadata(dist):
    """PEP 639: License-Expression and the LICENSE file, and no deprecation warning about the
    license from setuptools (a ``license = {text = ...}`` table gives one)."""
    sdist, wheel = dist
    log = (sdist.parent / "build.log").read_text()
    warned = [line for line in log.splitlines() if "deprecat" in line.lower() and "licen" in line.lower()]
    assert warned == [], warned
    dist_info = f"ftlm-{_project_version()}.dist-info"
    with zipfile.ZipFile(wheel) as zf:
        headers = zf.read(f"{dist_info}/METADATA").decode().split("\n\n", 1)[0].splitlines()
        shipped_license = zf.read(f"{dist_info}/licenses/LICENSE").decode()
    assert "License-Expression: MIT" in headers and "License-File: LICENSE" in headers, headers
    assert not [h for h in headers if h.startswith("License:")], headers   # the deprecated free-text field
    assert shipped_license == (ROOT / "LICENSE").read_text()
    assert shipped_license.startswith("MIT License\n") and "Copyright (c) 2026 the ftlm authors" in shipped_license
    with tarfile.open(sdist) as tf:
        assert "LICENSE" in {m.name.split("/", 1)[1] for m in tf.getmembers() if m.isfile()}

def test_installed_packages_come_from_the_wheel_not_the_checkout(venv):
    code = ("import importlib, json; print(json.dumps({p: importlib.import_module(p).__file__ for p in "
            + repr(sorted(PACKAGES)) + "}))")
    files = json.loads(venv.run(str(venv.python), "-c", code).stdout)
    for package, path in files.items():
        assert Path(path).resolve().is_relative_to(venv.root.resolve()), (package, path)
    # the compiled stepping loop is the wheel's too
    code = "from ftlm_cosim.stepping import library_path; print(library_path())"
    assert Path(venv.run(str(venv.python), "-c", code).stdout.strip()).resolve().is_relative_to(venv.root.resolve())
    assert venv.ftlm("--version").stdout.strip() == f"ftlm {_project_version()}"


def test_build_without_a_c_compiler_says_what_it_skipped(venv):
    env = dict(venv.env, PATH=str(venv.bin))            # the venv's python, no cc/gcc
    env.pop("CC", None)
    proc = venv.ftlm("build", "--output-dir", "build-no-cc", env=env)
    out = Path(venv.work, "build-no-cc")
    assert sorted(p.name for p in (out / "fmus").iterdir()) == [
        "FTLMPlant.fmu", "FixedTimeController.fmu", "PSFController.fmu", "Reference.fmu"]
    assert (out / "FTLM.ssp").is_file() and (out / "FTLM_PSF.ssp").is_file()
    assert not (out / "FTLM_native.ssp").exists() and not (out / "FTLM_PSF_native.ssp").exists()
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    from ftlm_native.build import NATIVE_MODELS

    assert f"skipped the native FMUs {', '.join(NATIVE_MODELS)}: no C compiler ('cc' not found" in lines[0]


def test_build_run_compare_sweep_bench_from_the_installed_wheel(venv, built_products):
    from ftlm_native.build import c_compiler

    version = _project_version()
    venv.ftlm("build")
    build = Path(venv.work, "build")
    # the installed wheel builds the same bytes as this checkout (reproducible builds:
    # no dates, paths or build-time guids in the FMUs and SSPs)
    for name in ("FTLMPlant", "FixedTimeController", "PSFController", "Reference", "FTLM", "FTLM_PSF"):
        ours = build / ("fmus" if name not in ("FTLM", "FTLM_PSF") else "") / built_products[name].name
        assert ours.read_bytes() == built_products[name].read_bytes(), name
    if c_compiler():
        from ftlm_native.build import NATIVE_MODELS

        assert all((build / "fmus" / f"{model}.fmu").is_file() for model in NATIVE_MODELS)
        # the native FMUs too, every platform's binary: the compilers see relative paths only
        for model in NATIVE_MODELS:
            assert (build / "fmus" / f"{model}.fmu").read_bytes() == built_products[model].read_bytes(), model

    venv.ftlm("run", "build/FTLM.ssp", "--stop-time", "1", "--quiet")
    from fmpy.util import read_csv

    result = read_csv(build / "FTLM.csv")
    assert len(result) == 1001 and result["time"][-1] == pytest.approx(1.0)

    venv.ftlm("compare", "--stop-time", "2", "--quiet")   # the default scenario: what every importer gets
    metrics = json.loads(Path(venv.work, "results", "compare-default", "metrics.json").read_text())
    assert metrics["ftlm_version"] == version and set(metrics["controllers"]) == {
        "fixed_time_default", "psf", "psf_own_loop_shaper", "fixed_time_as_written"}

    Path(venv.work, "tiny.toml").write_text(
        'ssp = ["build/FTLM.ssp", "build/FTLM_PSF.ssp"]\nstop_time = 0.05\n'
        '[grid]\n"plant.Ks2" = [2.0, 2.5]\n[output]\npath = "results/tiny"\n')
    venv.ftlm("sweep", "tiny.toml", "--workers", "1", "--quiet")
    tiny = Path(venv.work, "results", "tiny")
    assert f"Written by ftlm {version}." in (tiny / "summary.md").read_text()
    import pyarrow.parquet as pq

    table = pq.read_table(tiny / "runs.parquet")
    assert table.schema.metadata[b"ftlm_version"].decode() == version
    assert table.column("status").to_pylist() == ["ok"] * 4

    # the shipped example spec is found and expands to its 48 runs
    code = ("from ftlm.sweep_cli import example_spec; from ftlm_batch.spec import load_spec, expand_runs; "
            "print(len(expand_runs(load_spec(example_spec('sweep_robustness')))))")
    assert venv.run(str(venv.python), "-c", code).stdout.strip() == "48"

    venv.ftlm("bench", "--ssp-dir", "build", "--stop-time", "0.02", "--repeats", "1",
              "--tools", "ftlm_run", "floor")
    bench = json.loads(Path(venv.work, "results", "bench", "bench.json").read_text())
    assert bench["ftlm_version"] == version
    assert all("error" not in r for s in bench["systems"].values() for r in s["tools"].values())
