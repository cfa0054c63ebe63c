"""Shared fixtures: our FMUs, built once per test session; a sandbox for temporary folders."""
import tempfile

import pytest

from session_cache import shared_paths


@pytest.fixture(scope="session")
def built_products(tmp_path_factory):
    """Everything ``ftlm build`` writes (FMUs and SSPs), built once per session for every xdist
    worker: name -> path. Tests only read it."""
    from ftlm.build import build_all

    return shared_paths(tmp_path_factory, "build", build_all)


@pytest.fixture(scope="session")
def built_fmu(built_products):
    """``built_fmu(model)`` -> path of that FMI 2.0 pythonfmu FMU (``build_fmu(model, ...)``, the
    one ``ftlm build`` writes)."""
    return built_products.__getitem__


@pytest.fixture(scope="session")
def wine_prefix(tmp_path_factory):
    """The environment of wine64 runs with this session's own wine prefix, created once (wine's
    first start writes it: 15-20 s here), and its wineserver kept running until the session ends
    (each later start then takes under a second instead of 3-5 s); skips when wine64 or
    mingw-w64 is missing."""
    import os
    import subprocess
    import time

    from c_host_tools import EMULATED_PLATFORMS, wineserver

    platform = EMULATED_PLATFORMS["win64"]
    if platform.missing():
        pytest.skip(platform.missing())
    env = {**os.environ, "WINEPREFIX": str(tmp_path_factory.mktemp("wineprefix")), "WINEDEBUG": "-all"}
    server = wineserver()
    if server:   # -p: persistent; the server of this prefix only, started first, ended with -k below
        subprocess.run([server, "-p"], env=env, check=True, timeout=60)
    start = time.perf_counter()
    created = platform.run_command(["cmd", "/c", "exit"], env)
    assert created.returncode == 0, created.stderr[-2000:]
    print(f"\nwine prefix created in {time.perf_counter() - start:.1f} s")
    yield env
    if server:
        subprocess.run([server, "-k"], env=env, timeout=60)


@pytest.fixture()
def sandbox(tmp_path, monkeypatch):
    """Temporary folders go to tmp_path/tmp; afterwards it must be empty (clean-up on error)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    yield tmp
    leftovers = list(tmp.iterdir())
    assert leftovers == [], f"left behind: {leftovers}"
