"""robust-shaped: the shipped fixed-time set that works in every importer (selected by name: the
SSPs' default binding is the FMUs' own start values) and meets the paper-simulation targets.

It was tuned on other, shaped references (ftlm/studies/robust_tuning.py, ``search --for robust-shaped``);
here it runs on the paper's shaped reference: through the master under Jacobi coupling (the
one-step delay of libcosim and fmpy's simulate_ssp) at 1 and 2 ms, in libcosim bit for bit, and
in process against ftlm compare's targets (docs/ssp.md, "Which set FTLM.ssp binds").
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from ftlm.cli import main
from ftlm.studies.compare import SCENARIOS, evaluate_targets
from ftlm.interop import run_libcosim
from ftlm.parameter_sets import PARAMETER_SETS, matching_shaper
from ftlm.studies.robust_tuning import run_case
from ftlm_analysis.metrics import resolution_floors
from ftlm_cosim.master import Simulation, simulate
from ssp.package import SSPPackage
from test_interop_support import ANGLES, product  # noqa: F401

SET = PARAMETER_SETS["robust-shaped"]
LAW_F1 = ["controller.f1_1", "controller.f1_2"]
K_B = [SET["controller.k_b_1"], SET["controller.k_b_2"]]


def test_robust_shaped_is_the_law_on_the_composite_output_on_the_shaped_reference():
    assert SET["controller.variant"] == 1
    # the reference is the one of `shaped`: the shaper matched to the (paper-simulation) plant
    reference = {k: v for k, v in SET.items() if k.startswith("reference.")}
    assert reference == matching_shaper(PARAMETER_SETS["paper-simulation"])
    assert {k: v for k, v in PARAMETER_SETS["shaped"].items() if k.startswith("reference.")} == reference
    # plant, PSF gains, k_b and the RBF widths are paper-simulation's
    paper = PARAMETER_SETS["paper-simulation"]
    for k, v in paper.items():
        if k.startswith("plant.") or k.split(".", 1)[1].rsplit("_", 1)[0] in ("K1", "K2", "k_b", "xi", "xi_tau"):
            assert SET[k] == v, k


def test_robust_shaped_is_one_selection_away_and_every_set_undoes_its_shaper(product):
    with SSPPackage(product["FTLM"]) as pkg:
        assert pkg.default_sets == ["defaults"]   # the FMUs' start values: the shaped reference (ZVD x ZV)
        assert pkg.parameter_values[("reference", "mode1_shaper_1")].value == 2
        assert pkg.parameter_values[("reference", "mode2_shaper_2")].value == 1
        shaped = pkg.parameter_set_values("robust-shaped")
        assert shaped[("reference", "mode1_shaper_1")].value == 2
        assert set(pkg.parameter_values) >= set(shaped)   # the default names everything a set binds
        # the paper's law on the plain reference: every name robust-shaped sets is reset
        for name in ("paper-simulation", "robust-simulation", "tuned-simulation"):
            values = pkg.parameter_set_values(name)
            assert set(shaped) <= set(values), name
            assert values[("reference", "mode1_shaper_1")].value == 0, name
            assert values[("reference", "mode2_shaper_2")].value == 0, name
        assert pkg.parameter_set_values("paper-simulation")[("controller", "variant")].value == 0


@pytest.mark.parametrize("h", [1e-3, 2e-3])
def test_completes_20_s_under_jacobi_coupling_with_a_barrier_margin(product, h):
    with Simulation(product["FTLM"], signals=LAW_F1) as sim:
        result = sim.run(stop_time=20.0, step_size=h, parameter_set="robust-shaped", coupling="jacobi",
                         progress=False)
    assert result.rows == round(20.0 / h) + 1   # the guard refuses the step at the barrier: no early stop
    f1 = result.data[:, 1:3]
    margin = [float(np.min(K_B[j] - np.abs(f1[:, j]))) for j in range(2)]
    assert min(margin) > 0.3, margin


@pytest.mark.long   # a cell of the importer matrix: libcosim runs the pythonfmu SSP 20 s at 1 ms
def test_libcosim_runs_the_variant_20_s_at_1_ms_bit_identical_to_jacobi(product):
    ssp = product["FTLM"]
    signals = list(ANGLES) + LAW_F1 + ["controller.tau1", "controller.tau2", "reference.theta1_ref"]
    t, lc = run_libcosim(ssp, 20.0, None, signals=signals, parameter_set="robust-shaped")   # robust-shaped.ssd
    assert len(t) == 20000 and t[-1] == pytest.approx(20.0)
    assert float(np.max(np.abs(lc["reference.theta1_ref"]))) == pytest.approx(np.radians(15.0))
    ours = simulate(ssp, stop_time=20.0, progress=False, coupling="jacobi", signals=signals,
                    parameter_set="robust-shaped")
    for i, name in enumerate(ours.columns[1:], start=1):
        assert np.array_equal(ours.data[1:, i], lc[name]), name
    margin = [float(np.min(K_B[j] - np.abs(lc[LAW_F1[j]]))) for j in range(2)]
    assert min(margin) > 0.3, margin


# the two ends of docs/ssp.md's table (GS 1 ms, Jacobi 2 ms; the doc also has GS 2 ms and Jacobi 1 ms)
@pytest.mark.parametrize("coupling, h", [("gauss-seidel", 1e-3), ("jacobi", 2e-3)])
def test_every_paper_simulation_target_holds_against_psf_on_the_same_shaped_reference(coupling, h):
    # in process (closed_loop's loops give the master's floats), 20 s on the paper's shaped reference
    reference = {k.split(".", 1)[1]: v for k, v in SET.items() if k.startswith("reference.")}
    ft = run_case(SET, "ft", reference, 20.0, coupling, h)
    psf = run_case(PARAMETER_SETS["paper-simulation"], "psf", reference, 20.0, coupling, h)
    assert "failed_at" not in ft and "failed_at" not in psf
    targets = evaluate_targets("paper-simulation", {"fixed_time": ft, "psf": psf},
                               floors=resolution_floors(step_size=h))
    missed = [(t["metric"], t.get("ratio", t["values"])) for t in targets if not all(t["holds"])]
    assert missed == []
    assert len([t for t in targets if "steady_state" in t["metric"]]) == 4   # every window


def test_the_compare_scenario_pits_robust_shaped_against_psf_on_the_same_shaped_reference(built_products, tmp_path):
    scenario = SCENARIOS["robust-shaped"]
    runs = scenario.runs
    assert runs["fixed_time"].parameter_set == "robust-shaped" and runs["psf"].parameter_set == "shaped-psf-loop"
    assert runs["psf_clamped_hub_shaper"].parameter_set == "shaped"   # the same shaper as robust-shaped's
    assert runs["fixed_time_as_written"].parameter_set == "shaped"   # the paper's law stays on show
    out = tmp_path / "compare"
    assert main(["compare", "--scenario", "robust-shaped", "--build-dir", str(built_products["FTLM"].parent),
                 "--output-dir", str(out), "--stop-time", "2", "--quiet"]) == 0
    document = json.loads((out / "metrics.json").read_text())
    assert [(c["controller"], c["baseline"], c["targets_list"]) for c in document["comparisons"]] == [
        ("fixed_time", "psf", "paper-simulation"), ("fixed_time", "psf_clamped_hub_shaper", "paper-simulation"),
        ("fixed_time_as_written", "psf", "paper-simulation"),
        ("fixed_time_as_written", "psf_clamped_hub_shaper", "paper-simulation")]
    for name in ("psf", "fixed_time", "fixed_time_as_written", "psf_clamped_hub_shaper"):
        assert all(0.5 < d < 1.5 for d in document["controllers"][name]["shaper_delay_s"])   # shaped
    assert document["controllers"]["fixed_time"]["parameter_set"] == "robust-shaped"
    assert min(document["controllers"]["fixed_time"]["barrier_margin_law_min_rad"]) > 0


def test_the_search_cost_of_a_target_is_at_most_1_exactly_where_compare_says_it_holds():
    from ftlm.studies.compare import TARGETS
    from ftlm.studies.robust_tuning import target_cost
    from ftlm_analysis.metrics import STEADY_STATE_BASES, WINDOWS_S, window_key

    keys = []
    for _, key, kind, _ in TARGETS["paper-simulation"]:
        if kind != "margin>0":
            keys += [window_key(key, w) for w in WINDOWS_S] if key in STEADY_STATE_BASES else [key]
    rng = np.random.default_rng(3)
    floors = resolution_floors(step_size=2e-3)
    checked = {True: 0, False: 0}
    for _ in range(300):
        psf = {k: list(rng.uniform(0.001, 2.0, 2)) for k in keys}
        # around the bounds and within the floors of PSF's values, where the rules bite
        scale = rng.choice([0.4, 1.0, 1.25, 0.0])
        ft = {k: [max(0.0, v * (scale or 1.0) + rng.normal(0.0, 0.003)) for v in vs] for k, vs in psf.items()}
        for name in ("barrier_margin_law_min_rad", "barrier_margin_min_rad"):
            ft[name] = [0.1, 0.1]
        for entry in evaluate_targets("paper-simulation", {"fixed_time": ft, "psf": psf}, floors=floors):
            if entry["kind"] == "margin>0":
                continue
            for j in range(2):
                assert (target_cost(entry, j) <= 1.0) == entry["holds"][j], (entry, j)
                checked[entry["holds"][j]] += 1
    assert min(checked.values()) > 100   # both sides of every rule were exercised
