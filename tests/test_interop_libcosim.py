"""libcosim (libcosimpy) and fmpy's simulate_ssp run our SSPs with their own loaders.

Both are Jacobi-type masters: every FMU steps from t_k with inputs taken from the
outputs available after the previous step, so the controller's torque (direct
feedthrough in our Gauss-Seidel master) reaches the plant one communication step
later. ``ftlm run --coupling jacobi`` steps the FMUs the way libcosim does (the same
calls per FMU, the same nanosecond clock): expected bit-identical to libcosim, and
equal to fmpy's simulate_ssp up to the rounding of fmpy's accumulated clock (measured
< 3e-12 rad over 20 s of PSF). The default Gauss-Seidel coupling differs from both by an
O(h) amount (halving h halves it): measured at h = 1 ms, PSF 2.6e-4 rad (theta1) and
3.8e-4 rad (alpha2) over 0.5 s.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ftlm import systems
from ftlm.interop import run_fmpy_ssp, run_libcosim, to_nanoseconds
from ftlm_cosim.master import simulate
from ftlm_io.errors import FtlmError
from ftlm.parameter_sets import PAPER_SIMULATION, PARAMETER_SETS, SSP_PARAMETER_SETS
from ssp.package import SSPPackage
from ssp.writer import build_ssp
from test_interop_support import ANGLES, max_angle_difference, product  # noqa: F401

pytest.importorskip("libcosimpy")

SIGNALS = list(ANGLES) + ["controller.tau1", "controller.tau2"]


def _ours(ssp, stop, h, **kw):
    r = simulate(ssp, stop_time=stop, step_size=h, progress=False, **kw)
    return {c: r.data[1:, i] for i, c in enumerate(r.columns)}   # samples after each step


def _bound_to(product, system, parameter_set, folder):
    """``system`` rebuilt with ``parameter_set`` bound by default (what libcosim and fmpy run)."""
    spec = dataclasses.replace(systems.SYSTEMS[system], parameter_sets=(parameter_set,))
    return build_ssp(spec, product["dir"] / "fmus", folder / f"{system}-{parameter_set}.ssp",
                     parameter_sets=SSP_PARAMETER_SETS)


def _identical(a, b, n=None):
    return all(np.array_equal(np.asarray(a[s])[:n], np.asarray(b[s])[:n]) for s in SIGNALS)


def test_step_size_is_nanoseconds():
    assert to_nanoseconds(1e-3) == 1_000_000
    assert to_nanoseconds(2.5e-4) == 250_000


@pytest.fixture(scope="module")
def psf_runs(product):
    """FTLM_PSF over 20 s at 1 and 2 ms: ours (Jacobi), libcosim, fmpy."""
    ssp = product["FTLM_PSF"]
    runs = {}
    for h in (1e-3, 2e-3):
        t_lc, lc = run_libcosim(ssp, 20.0, h, signals=SIGNALS)
        t_fm, fm = run_fmpy_ssp(ssp, 20.0, h)
        runs[h] = (_ours(ssp, 20.0, h, coupling="jacobi"), (t_lc, lc), (t_fm, fm))
    return runs


@pytest.mark.parametrize("h", [1e-3, 2e-3])
def test_jacobi_coupling_is_libcosim_bit_for_bit_over_20_s(psf_runs, h):
    ours, (t_lc, lc), _ = psf_runs[h]
    n = round(20.0 / h)
    assert len(t_lc) == len(ours["time"]) == n
    assert np.abs(t_lc - ours["time"]).max() < 1e-12
    assert _identical(lc, ours)
    assert np.abs(ours["controller.tau1"]).max() > 1.0   # the loop did something


@pytest.mark.parametrize("h", [1e-3, 2e-3])
def test_jacobi_coupling_matches_fmpy_simulate_ssp_over_20_s(psf_runs, h):
    ours, (_, lc), (t_fm, fm) = psf_runs[h]
    n = len(ours["time"])
    assert np.abs(t_fm[:n] - ours["time"]).max() < 1e-9   # fmpy's clock is accumulated
    assert max_angle_difference(fm, ours, n) < 1e-9
    assert max_angle_difference(fm, lc, n) < 1e-9       # the two importers agree as well
    assert np.abs(fm["controller.tau1"][:n] - ours["controller.tau1"]).max() < 1e-7


def test_the_paper_law_under_libcosim_is_our_jacobi_run_bit_for_bit(product, tmp_path):
    ssp = _bound_to(product, "FTLM", "paper-simulation", tmp_path)
    # 1 ms: the chaotic fixed-time loop (differences grow ~e-fold every 0.04 s after 0.3 s)
    _, lc = run_libcosim(ssp, 3.0, 1e-3, signals=SIGNALS)
    assert _identical(lc, _ours(ssp, 3.0, 1e-3, coupling="jacobi"))
    # fmpy: the same up to its clock's rounding, which the loop amplifies after ~0.4 s
    _, fm = run_fmpy_ssp(ssp, 0.7, 1e-3)
    ours = _ours(ssp, 0.7, 1e-3, coupling="jacobi")
    assert max_angle_difference(fm, ours, len(ours["time"])) < 1e-9


def test_the_paper_law_fails_at_the_same_step_under_libcosim_and_jacobi(product, tmp_path):
    ssp = _bound_to(product, "FTLM", "paper-simulation", tmp_path)
    _, lc = run_libcosim(ssp, 1.0, 2e-3, signals=SIGNALS, allow_failure=True)
    k = len(lc["plant.theta1"])   # libcosim completed k steps, then the controller refused one
    assert 10 < k < 500
    with pytest.raises(FtlmError) as failure:
        simulate(ssp, stop_time=1.0, step_size=2e-3, progress=False, coupling="jacobi")
    assert f"controller: fmi2DoStep returned discard at t = {k * 2e-3:.9g} s" in str(failure.value)
    assert "barrier violated" in str(failure.value)
    assert _identical(lc, _ours(ssp, k * 2e-3, 2e-3, coupling="jacobi"))


@pytest.mark.parametrize("system, stop, tol", [("FTLM_PSF", 0.5, 1e-3), ("FTLM", 0.3, 4e-3)])
def test_gauss_seidel_differs_from_the_importers_by_the_one_step_delay(product, tmp_path, system, stop, tol):
    ssp = _bound_to(product, system, "paper-simulation", tmp_path)
    # step size from the osp:FixedStepAlgorithm annotation (None): 1 ms
    t_lc, lc = run_libcosim(ssp, stop, None, signals=SIGNALS)
    ours = _ours(ssp, stop, 1e-3)
    n = len(t_lc)
    assert n == round(stop / 1e-3) and np.allclose(t_lc, ours["time"])
    assert _identical(lc, _ours(ssp, stop, 1e-3, coupling="jacobi"))
    d = max_angle_difference(lc, ours)
    assert 1e-7 < d < tol   # not identical (the delay is real), but close


def test_the_gauss_seidel_difference_is_first_order_in_the_step_size(product):
    ssp = product["FTLM_PSF"]
    d = {}
    for h in (1e-3, 5e-4):
        _, lc = run_libcosim(ssp, 0.4, h, signals=list(ANGLES))
        d[h] = max_angle_difference(lc, _ours(ssp, 0.4, h))
    assert 0.4 < d[5e-4] / d[1e-3] < 0.6


def test_libcosim_applies_our_component_level_bindings(product, tmp_path):
    # a parameter set that differs from the FMUs' start values: libcosim must see it
    values = dict(PAPER_SIMULATION, **{"controller.K1_1": 20.0, "controller.K2_1": 2.0, "plant.b_r1": 0.2})
    spec = dataclasses.replace(systems.FTLM_PSF, parameter_sets=("custom",))
    ssp = build_ssp(spec, product["dir"] / "fmus", tmp_path / "custom.ssp", parameter_sets={"custom": values})
    _, lc = run_libcosim(ssp, 0.4, 1e-3, signals=SIGNALS)
    _, lc_default = run_libcosim(product["FTLM_PSF"], 0.4, 1e-3, signals=SIGNALS)
    assert _identical(lc, _ours(ssp, 0.4, 1e-3, coupling="jacobi"))
    assert max_angle_difference(lc, lc_default) > 1e-3


def test_libcosim_initial_values_select_a_set_with_integer_parameters(product, tmp_path):
    # libcosimpy cannot select a set by name: its values go in as initial values, the
    # Integer `variant` through integer_initial_value
    ssp = _bound_to(product, "FTLM", "paper-simulation", tmp_path)
    with SSPPackage(ssp) as pkg:
        declared = pkg.components["controller"].variables
    tuned = {k: v for k, v in PARAMETER_SETS["tuned-simulation"].items()
             if k.startswith("controller.") and k.split(".", 1)[1] in declared}
    _, lc = run_libcosim(ssp, 0.5, 1e-3, signals=SIGNALS, initial_values=tuned)
    assert _identical(lc, _ours(ssp, 0.5, 1e-3, coupling="jacobi", overrides=tuned))
    assert max_angle_difference(lc, _ours(ssp, 0.5, 1e-3, coupling="jacobi")) > 1e-3
    with pytest.raises(FtlmError, match="controller.nope"):
        run_libcosim(ssp, 0.1, 1e-3, signals=SIGNALS, initial_values={"controller.nope": 1.0})


def test_fmpy_simulate_ssp_with_a_parameter_set(product):
    ssp = product["FTLM_PSF"]
    _, fm = run_fmpy_ssp(ssp, 0.4, 1e-3, parameter_set="paper-experiment")
    ours = _ours(ssp, 0.4, 1e-3, parameter_set="paper-experiment", coupling="jacobi")
    default = _ours(ssp, 0.4, 1e-3, coupling="jacobi")
    n = len(ours["time"])
    assert max_angle_difference(fm, ours, n) < 1e-9
    assert max_angle_difference(ours, default) > 1e-3


@pytest.mark.parametrize("system", ["FTLM", "FTLM_PSF"])
def test_every_shipped_set_under_libcosim_is_our_jacobi_run_bit_for_bit(product, system):
    # libcosim selects a set by loading its variant SSD; ours applies resources/<set>.ssv
    ssp = product[system]
    with SSPPackage(ssp) as pkg:
        sets = list(pkg.available_sets)
    assert len(sets) >= 5
    for name in sets:
        _, lc = run_libcosim(ssp, 0.3, None, signals=SIGNALS, parameter_set=name)
        assert _identical(lc, _ours(ssp, 0.3, 1e-3, coupling="jacobi", parameter_set=name)), name
