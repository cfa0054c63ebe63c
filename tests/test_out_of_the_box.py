"""What every importer gets: the default SSPs run with NO parameter set argument, i.e. the FMUs'
own start values (the sampled fixed-time law, implicit with the computation delay, on the
reference shaped ZVD x ZV; PSF with the paper's gains on the same reference).

Each run is 20 s; barrier_status (the fixed-time controller's) must be 0 at every recorded step,
and the end state (angles, deflections, torque) must be the same everywhere:

* bit for bit where the clock is the same: libcosim (integer nanoseconds, the same t_k = k h)
  against our master under Jacobi coupling, which is how libcosim couples, and the native SSP
  against the pythonfmu one (bit-identical twins);
* within 1e-12 between our two couplings for the fixed-time default: the computation delay makes
  the controller's output at t_k independent of the plant's output at t_k, so both couplings
  compute one loop, but at 1 ms not bit for bit (measured 1e-17 rad, 1e-14 N m after 20 s; at a
  power-of-two step they are, tests/test_fmu_sampled.py, so it is rounding such a step avoids); PSF has
  direct feedthrough, so there the two couplings are two loops a one-step delay apart;
* within 1e-9 rad in fmpy's simulate_ssp, which adds its time up in floats (t_k + h + h ...), so
  the reference it samples differs from ours in the last bits; the loop is stable, so the
  difference stays that small.

CI time: every importer at 1 ms, 2 ms in ours and fmpy only; the pythonfmu SSPs in libcosim (the
slowest cells) only at 1 ms, in CI's long step (pytest -m long); Ecos on the native SSP (its master
initialises differently: the same outcome, a small difference); CoFmuPy skips where no Python with
it is found.
"""
from __future__ import annotations

import numpy as np
import pytest

from ftlm.studies import interop_matrix as im
from ftlm.systems import DEFAULT_SET
from session_cache import shared
from test_interop_support import product  # noqa: F401

STOP = 20.0
STATE = im.STATE
BARRIER = "controller.barrier_status"
LAW_F1 = ("controller.f1_1", "controller.f1_2")
K_B = (0.6, 0.4)   # the fixed-time controller's start values (test_the_barrier_is_the_start_values below)


def _signals(ssp, integers=True):
    if "PSF" in ssp:
        return list(STATE)
    # our master records Real connectors only: there the law's own f1, whose |f1| < k_b is what
    # barrier_status reports (and a violation stops the run: the default barrier_guard)
    return list(STATE) + ([BARRIER] if integers else list(LAW_F1))


def _ours(path, h, coupling):
    from ftlm_cosim.master import simulate

    names = _signals(path.name, integers=False)
    r = simulate(path, stop_time=STOP, step_size=h, progress=False, signals=names, coupling=coupling)
    columns = {c: r.data[:, i] for i, c in enumerate(r.columns)}
    signals = {s: columns[s] for s in names}
    if "PSF" not in path.name:
        inside = all(np.all(np.abs(signals[f1]) < k_b) for f1, k_b in zip(LAW_F1, K_B))
        signals[BARRIER] = np.zeros_like(signals[LAW_F1[0]]) if inside else np.ones_like(signals[LAW_F1[0]])
    return columns["time"], signals


def _fmpy(path, h):
    from fmpy.ssp.simulation import simulate_ssp

    result = simulate_ssp(str(path), stop_time=STOP, step_size=h)   # no other argument: what a user types
    # fmpy labels a row with the step's start time and holds the values after the step; its float
    # clock may take one step more than stop / h: keep the rows up to t = stop
    n = round(STOP / h)
    rows = result[:n]
    return np.asarray(rows["time"]) + h, {s: np.asarray(rows[s]) for s in _signals(path.name)}


def _libcosim(path, h):
    from ftlm.interop import run_libcosim

    return run_libcosim(path, STOP, h, signals=_signals(path.name))


RUNNERS = {"ours": lambda p, h: _ours(p, h, "gauss-seidel"), "ours-jacobi": lambda p, h: _ours(p, h, "jacobi"),
           "fmpy": _fmpy, "libcosim": _libcosim}
# (ssp, h) -> importers run there
PLAN = {("FTLM", 1e-3): ("ours", "ours-jacobi", "fmpy", "libcosim"),
        ("FTLM", 2e-3): ("ours", "ours-jacobi", "fmpy"),
        ("FTLM_native", 1e-3): ("ours", "ours-jacobi", "fmpy", "libcosim"),
        ("FTLM_native", 2e-3): ("ours", "ours-jacobi"),
        ("FTLM_PSF", 1e-3): ("ours", "ours-jacobi", "fmpy", "libcosim"),
        ("FTLM_PSF", 2e-3): ("ours", "ours-jacobi", "fmpy")}


@pytest.fixture(scope="module")
def runs(product, tmp_path_factory):
    """``runs(ssp, h, importer)`` -> (time, signals) of that 20 s run, run once per session for every
    xdist worker (kept as .npy arrays: the same floats)."""
    cache = {}

    def make(ssp, h, importer, folder):
        time, signals = RUNNERS[importer](product[ssp], h)
        np.savez(folder / "run.npz", time=time, **signals)
        return str(folder / "run.npz")

    def run(ssp, h, importer):
        key = (ssp, h, importer)
        if key not in cache:
            if ssp not in product:
                pytest.skip(f"{ssp} not built (the native FMUs need a C compiler)")
            path = shared(tmp_path_factory, f"out-of-the-box-{ssp}-{h}-{importer}",
                          lambda folder: make(ssp, h, importer, folder))
            with np.load(path) as arrays:
                cache[key] = arrays["time"], {s: arrays[s] for s in arrays.files if s != "time"}
        return cache[key]
    return run


def _end(run):
    _time, signals = run
    return np.array([signals[s][-1] for s in STATE])


# the rows where libcosim runs a pythonfmu SSP 20 s at 1 ms (the slowest cells: minutes each) are in
# the long step; the native SSP's row, libcosim included, is in the suite
LONG_ROWS = {("FTLM", 1e-3), ("FTLM_PSF", 1e-3)}


@pytest.mark.parametrize("ssp, h", [pytest.param(*row, marks=[pytest.mark.long] if row in LONG_ROWS else [])
                                    for row in PLAN])
def test_the_default_runs_20_s_without_a_parameter_set_in_every_importer(runs, ssp, h):
    ends = {}
    for importer in PLAN[(ssp, h)]:
        time, signals = runs(ssp, h, importer)
        assert len(time) in (round(STOP / h), round(STOP / h) + 1), (importer, len(time))
        assert time[-1] == pytest.approx(STOP, abs=1e-9), importer
        assert all(np.all(np.isfinite(signals[s])) for s in STATE), importer
        if BARRIER in signals:
            assert np.all(signals[BARRIER] == 0), (importer, float(time[np.argmax(signals[BARRIER] != 0)]))
        ends[importer] = _end((time, signals))
    # it is a loop that moves: the hub follows the 15 deg / 10 deg square wave, not a stopped controller
    assert np.abs(runs(ssp, h, "ours")[1]["plant.theta1"]).max() > np.radians(14.0)
    jacobi = ends["ours-jacobi"]
    if "PSF" in ssp:
        # PSF has direct feedthrough (no computation delay): Gauss-Seidel and Jacobi coupling are
        # two loops, the one-step delay apart; each completes, and the Jacobi importers match Jacobi
        assert 0.0 < np.abs(ends["ours"] - jacobi).max() < 0.1
    else:
        # the computation delay: both couplings compute one loop, the same to rounding (measured at
        # 1 and 2 ms: 1e-17 rad and 1e-14 N m apart after 20 s; bit for bit at a power-of-two step,
        # tests/test_fmu_sampled.py)
        assert np.abs(ends["ours"] - jacobi).max() < 1e-12, ends["ours"] - jacobi
    if "libcosim" in ends:   # integer nanoseconds: the same t_k = k h as ours
        assert np.array_equal(ends["libcosim"], jacobi), ends["libcosim"] - jacobi
    if "fmpy" in ends:   # its float clock: not bit for bit, and no further off than rounding
        assert np.abs(ends["fmpy"] - jacobi).max() < 1e-9, ends["fmpy"] - jacobi


@pytest.mark.parametrize("h", [1e-3, 2e-3])
def test_the_native_ssp_is_the_pythonfmu_one_bit_for_bit(runs, h):
    python, native = runs("FTLM", h, "ours"), runs("FTLM_native", h, "ours")
    for s in [*STATE, *LAW_F1]:
        assert np.array_equal(python[1][s], native[1][s]), s


def test_the_barrier_is_the_start_values(product):
    from ssp.package import SSPPackage

    with SSPPackage(product["FTLM"]) as pkg:
        assert tuple(float(pkg.parameter_values[("controller", f"k_b_{j}")].value) for j in (1, 2)) == K_B


def test_fmpy_simulate_ssp_with_nothing_but_stop_time_and_step_size(product):
    """The line a user of fmpy types, exactly: ``simulate_ssp('build/FTLM.ssp', stop_time=20,
    step_size=0.002)``."""
    from fmpy.ssp.simulation import simulate_ssp

    result = simulate_ssp(str(product["FTLM"]), stop_time=20, step_size=0.002)
    # a row per step, labelled with the step's start; fmpy's float clock takes one step more
    assert len(result) in (10000, 10001) and result["time"][-1] >= 20.0 - 0.002 - 1e-9
    assert np.all(result[BARRIER] == 0) and np.all(np.isfinite(result["plant.theta1"]))


@pytest.mark.parametrize("importer", ["ecos", "cofmupy"])
def test_ecos_and_cofmupy_run_the_native_default(runs, product, importer):
    if importer == "ecos" and im.ecos_library_path() is None:
        pytest.skip("Ecos needs libtbb.so.12 (pip install tbb) beside ecospy")
    if importer == "cofmupy" and im.cofmupy_python() is None:
        pytest.skip("no Python with cofmupy 1.0.0: it pins fmpy 0.3.20, pythonfmu 0.6.3 and pythonfmu3 0.3.3, so it "
                    "cannot share the project's venv; set $" + im.COFMUPY_ENV + " or create .venv-cofmupy "
                    "(docs/interop.md)")
    ssp = "FTLM_native" if importer == "ecos" else "FTLM_PSF_native"
    if ssp not in product:
        pytest.skip(f"{ssp} not built (the native FMUs need a C compiler)")
    cell = im.run_cell(importer, product[ssp], DEFAULT_SET, DEFAULT_SET, stop=STOP, h=1e-3)
    assert cell["status"] == "completes", cell.get("error")
    assert cell["time"] == pytest.approx(STOP, abs=1e-9)
    ours = im.run_cell("ours-jacobi", product[ssp], DEFAULT_SET, DEFAULT_SET, stop=STOP, h=1e-3)
    difference = max(abs(cell["end"][s] - ours["end"][s]) for s in STATE)
    # another master's initialization: the same loop, not the same floats (docs/interop.md)
    assert difference < 1e-3, (cell["end"], ours["end"])
