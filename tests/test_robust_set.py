"""robust-simulation, FTLM.ssp's default binding until robust-shaped (tests/test_robust_shaped.py):
a loop that works in every importer, on the plain reference.

It was tuned on other references (ftlm/studies/robust_tuning.py); here it is scored on the paper's
reference over 20 s. Measured: completes under Gauss-Seidel and Jacobi coupling at 1 and 2 ms
with the law's barrier margin >= 0.38 rad on both joints. Of ftlm compare's paper-simulation
targets against PSF under the same coupling it meets vibration RMS, peak torque, both barrier
margins and the steady-state error in the 2 s window; it misses the max tracking error (17 % /
4 % above PSF's), the steady-state error in the 3 and 4 s windows, the vibration settling time
(4-6 % longer) and, at Jacobi 2 ms, the 1 s window on joint 2 (0.405) (docs/ssp.md, "Which set
FTLM.ssp binds"). No shipped set meets all of them (tuned-simulation misses three).
"""
from __future__ import annotations

import numpy as np
import pytest

from ftlm.studies.compare import evaluate_targets
from ftlm.interop import run_libcosim
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm.studies.robust_tuning import run_case
from ftlm_cosim.master import simulate
from ssp.package import SSPPackage
from test_interop_support import ANGLES, product  # noqa: F401

ROBUST = PARAMETER_SETS["robust-simulation"]
LAW_F1 = ["controller.f1_1", "controller.f1_2"]


def test_ftlm_ssp_ships_robust_simulation_as_a_variant(product):
    with SSPPackage(product["FTLM"]) as pkg:
        assert "robust-simulation" in pkg.available_sets
        values = pkg.parameter_set_values("robust-simulation")
        assert values[("controller", "variant")].value == 1
        assert values[("reference", "mode1_shaper_1")].value == 0   # the plain reference
        # the default binding (the FMUs' start values) names every name a set binds, so an importer
        # that applies only the default binding has a value for each of the set's names
        assert set(values) <= set(pkg.parameter_values)


# the targets it misses (see the module docstring); any other miss fails the test
MISSES = {"tracking_error_max_deg", "tracking_error_steady_state_3s_deg", "tracking_error_steady_state_4s_deg",
          "vibration_settling_time_s"}


@pytest.mark.parametrize("coupling, h", [("gauss-seidel", 1e-3), ("jacobi", 1e-3), ("jacobi", 2e-3)])
def test_the_paper_targets_under_both_couplings(coupling, h):
    # in process: closed_loop's loops give the master's floats (tests/test_system.py)
    ft = run_case(ROBUST, "ft", {}, 20.0, coupling, h)
    psf = run_case(PARAMETER_SETS["paper-simulation"], "psf", {}, 20.0, coupling, h)
    assert "failed_at" not in ft
    targets = evaluate_targets("paper-simulation", {"fixed_time": ft, "psf": psf})
    missed = {t["metric"] for t in targets if not all(t["holds"])}
    allowed = MISSES | ({"tracking_error_steady_state_1s_deg"} if h == 2e-3 else set())
    assert missed <= allowed, missed - allowed
    held = {t["metric"] for t in targets if all(t["holds"])}
    assert {"vibration_rms_deg", "torque_peak_Nm", "barrier_margin_law_min_rad", "barrier_margin_min_rad",
            "tracking_error_steady_state_2s_deg"} <= held
    assert min(ft["barrier_margin_law_min_rad"]) > 0.35
    settling = next(t for t in targets if t["metric"] == "vibration_settling_time_s")["ratio"]
    assert max(settling) < 1.1


@pytest.mark.long   # a cell of the importer matrix: libcosim runs the pythonfmu SSP 20 s at 1 ms
def test_it_completes_20_s_in_libcosim_at_1_ms_without_touching_the_barrier(product):
    ssp = product["FTLM"]
    t, lc = run_libcosim(ssp, 20.0, None, signals=list(ANGLES) + LAW_F1 + ["controller.tau1"],
                         parameter_set="robust-simulation")
    assert len(t) == 20000 and t[-1] == pytest.approx(20.0)
    k_b = [ROBUST["controller.k_b_1"], ROBUST["controller.k_b_2"]]
    margin = [float(np.min(k_b[j] - np.abs(lc[LAW_F1[j]]))) for j in range(2)]
    assert min(margin) > 0.35
    ours = simulate(ssp, stop_time=20.0, progress=False, coupling="jacobi", parameter_set="robust-simulation",
                    signals=list(ANGLES) + LAW_F1 + ["controller.tau1"])
    for i, name in enumerate(ours.columns[1:], start=1):
        assert np.array_equal(ours.data[1:, i], lc[name]), name


def test_it_completes_under_jacobi_at_2_ms(product):
    result = simulate(product["FTLM"], stop_time=20.0, step_size=2e-3, progress=False, coupling="jacobi",
                      parameter_set="robust-simulation", signals=LAW_F1)
    assert result.rows == 10001
    assert np.abs(result.data[:, 1]).max() < ROBUST["controller.k_b_1"]
    assert np.abs(result.data[:, 2]).max() < ROBUST["controller.k_b_2"]
