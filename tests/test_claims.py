"""The paper's claims as one list (ftlm_analysis.claims), scored alike for every comparison, and
the closed-loop modes the per-controller shapers are designed for (ftlm_analysis.loop_modes)."""
import math

import numpy as np
import pytest

from ftlm.parameter_sets import PARAMETER_SETS, plant_parameters
from ftlm.studies.compare import SCENARIOS, comparison_rows
from ftlm_analysis.claims import PAPER_CLAIMS, count, evaluate, headline, summarise
from ftlm_analysis.loop_modes import identified_modes, linearised_psf_modes
from ftlm_analysis.metrics import KEYS, WINDOWS_S, resolution_floors, run_metrics, window_key
from ftlm_plant.dynamics import clamped_hub_modes

FLOORS = resolution_floors()


def _metrics(value: float) -> dict:
    return {k: [value, value] for k in KEYS}


def test_a_difference_within_the_floor_is_a_tie_and_the_headline_counts_it_as_one():
    psf = _metrics(1.0)
    ft = _metrics(1.0)
    ft["tracking_error_max_deg"] = [0.5, 1.0 - FLOORS["tracking_deg"][1] / 2]     # win / tie
    ft["vibration_max_deg"] = [1.0 + 2 * FLOORS["vibration_deg"][0], 0.5]          # loss / win
    ft["torque_peak_Nm"] = [1.25, 1.3]                                             # met / missed
    ft["barrier_margin_min_rad"] = [0.1, -0.01]                                     # met / missed
    for w in WINDOWS_S:   # steady-state tracking: a win in every window but the 4 s one (a tie there)
        ft[window_key("tracking_error_steady_state_deg", w)] = [0.5 if w < 4 else 1.0, 0.5]
    entries = evaluate(PAPER_CLAIMS, {"ft": ft, "psf": psf}, "ft", "psf", FLOORS)
    rows = {r["target"]: r["verdict"] for r in summarise(entries)}
    assert rows["max tracking error lower"] == ["win", "tie"]
    assert rows["max vibration lower"] == ["loss", "win"]
    assert rows["peak torque <= 1.25 x"] == ["met", "missed"]
    assert rows["abs(theta - theta_d) < k_b at every step (hub error)"] == ["met", "missed"]
    assert rows["steady-state tracking error lower"] == ["tie", "win"]
    assert rows["steady-state vibration lower"] == ["tie", "tie"]     # equal values
    counts = count(summarise(entries))
    # 6 comparative claims x 2 joints, 2 bounds x 2 joints
    assert sum(counts[k] for k in ("win", "tie", "loss")) == 12 and counts["met"] + counts["missed"] == 4
    assert counts["win"] == 3 and counts["loss"] == 1 and counts["tie"] == 8
    assert headline(summarise(entries)).startswith("3 wins, 8 ties")
    # every steady-state claim is evaluated in every window, the rest once
    steady = [e for e in entries if e["window_s"] is not None]
    assert len(steady) == 3 * len(WINDOWS_S)


def test_a_loss_in_one_window_is_a_loss():
    psf, ft = _metrics(1.0), _metrics(0.5)
    ft[window_key("vibration_steady_state_deg", 1.0)] = [2.0, 0.5]
    rows = {r["target"]: r["verdict"] for r in summarise(evaluate(PAPER_CLAIMS, {"a": ft, "b": psf}, "a", "b"))}
    assert rows["steady-state vibration lower"] == ["loss", "win"]


def test_every_comparison_of_every_scenario_scores_the_papers_claims_first_in_the_same_order():
    paper = [c.text for c in PAPER_CLAIMS]
    assert {c.key for c in PAPER_CLAIMS} >= {
        "tracking_error_max_deg", "vibration_max_deg", "tracking_error_steady_state_deg",
        "vibration_steady_state_deg", "vibration_steady_state_peak_to_peak_deg", "torque_peak_Nm"}
    for name, scenario in SCENARIOS.items():
        assert scenario.comparisons, name
        for comparison in scenario.comparisons:
            rows = [r.text for r in comparison_rows(comparison)]
            assert rows[:len(paper)] == paper, (name, comparison)
            assert len(rows) == len(set(rows))
            assert {comparison.controller, comparison.baseline} <= set(scenario.runs), (name, comparison)


def test_steady_state_peak_to_peak_is_taken_within_the_windows_not_over_the_run():
    t = np.arange(0.0, 10.0, 1e-3)
    dref = np.where(t < 0.5, 1.0, 0.0)                 # one move, then at rest
    alpha = np.where(t < 3.0, 5.0 * np.sin(20 * t), 0.1 * np.sin(20 * t))   # large transient, small residual
    pair = lambda x: np.vstack([x, x])
    m = run_metrics(t, pair(np.zeros_like(t)), pair(np.zeros_like(t)), pair(dref), pair(np.radians(alpha)),
                    pair(np.zeros_like(t)), k_b=[1.0, 1.0])
    assert m["vibration_peak_to_peak_deg"][0] == pytest.approx(10.0, rel=1e-3)
    assert m["vibration_steady_state_peak_to_peak_deg"][0] == pytest.approx(0.2, rel=1e-3)
    assert m[window_key("vibration_steady_state_peak_to_peak_deg", 1.0)][0] == pytest.approx(0.2, rel=1e-3)


def test_the_linearised_psf_loop_has_its_own_modes_and_tends_to_the_clamped_hub_modes_for_stiff_gains():
    values = PARAMETER_SETS["paper-simulation"]
    plant = plant_parameters(values)
    modes = linearised_psf_modes(plant, (values["controller.K1_1"], values["controller.K1_2"]),
                                 (values["controller.K2_1"], values["controller.K2_2"]))
    assert len(modes) == 2
    (w1, z1), (w2, z2) = modes
    assert w1 == pytest.approx(7.283, abs=5e-3) and z1 == pytest.approx(0.0971, abs=5e-4)
    assert w2 == pytest.approx(18.45, abs=1e-2) and z2 == pytest.approx(0.280, abs=1e-3)
    # a PSF that holds the hubs (stiff gains) rings at the clamped-hub modes
    stiff = linearised_psf_modes(plant, (1e6, 1e6), (1e3, 1e3))
    for (w, z), (wc, zc) in zip(stiff, clamped_hub_modes(plant)):
        assert w == pytest.approx(wc, rel=1e-3) and z == pytest.approx(zc, abs=2e-3)


def test_the_psf_loop_sets_carry_the_linearised_modes_and_only_the_shaper_differs():
    for shaped, loop in (("shaped", "shaped-psf-loop"), ("virtual-rig-shaped", "virtual-rig-shaped-psf-loop"),
                         ("paper-decoupled-shaped", "paper-decoupled-shaped-psf-loop")):
        a, b = PARAMETER_SETS[shaped], PARAMETER_SETS[loop]
        assert set(a) == set(b)
        differ = {k for k in a if a[k] != b[k]}
        assert differ and all(k.startswith("reference.mode") for k in differ), differ
        modes = linearised_psf_modes(plant_parameters(b), (b["controller.K1_1"], b["controller.K1_2"]),
                                     (b["controller.K2_1"], b["controller.K2_2"]))
        assert b["reference.mode1_omega_1"] == pytest.approx(modes[0][0], rel=1e-15)
        assert b["reference.mode2_zeta_2"] == pytest.approx(modes[1][1], rel=1e-15)


def test_identification_recovers_two_modes_from_a_free_decay():
    t = np.arange(0.0, 12.0, 1e-3)
    dref = np.where((t % 6.0) < 0.3, 1.0, 0.0)       # rests from 0.3 s and 6.3 s
    since = np.where(t % 6.0 >= 0.3, (t % 6.0) - 0.3, 0.0)
    modes = [(7.3, 0.097), (18.4, 0.28)]

    def decay(amplitudes):
        x = np.zeros_like(t)
        for (w, z), a in zip(modes, amplitudes):
            x += a * np.exp(-z * w * since) * np.cos(w * math.sqrt(1 - z * z) * since)
        return x

    alpha = np.vstack([decay((1.0, 0.5)), decay((0.3, 1.0))])
    found = identified_modes(t, alpha, np.vstack([dref, dref]))
    assert len(found) == 2
    for (w, z), (wf, zf) in zip(modes, found):
        assert wf == pytest.approx(w, rel=1e-3) and zf == pytest.approx(z, abs=1e-3)


def test_the_fixed_time_law_rings_at_the_clamped_hub_mode_so_its_shaper_is_the_clamped_hub_one():
    # identified from a 10 s in-process run of the law as written (paper-simulation, unshaped)
    from ftlm.studies.rig_study import make_controllers, make_plant
    from ftlm_analysis.closed_loop import simulate
    from ftlm_controller.reference import ReferenceGenerator, ReferenceParams

    values = PARAMETER_SETS["paper-simulation"]
    ft, _, _ = make_controllers(values)
    out = simulate(ft, make_plant(values), ReferenceGenerator(ReferenceParams.plain()), 10.0, 1e-3)   # unshaped
    pair = lambda f: np.vstack([out[f.format(1)], out[f.format(2)]])
    found = identified_modes(out["time"], pair("alpha{}"), pair("dtheta{}_ref"))
    first_clamped = clamped_hub_modes(plant_parameters(values))[0]
    first_psf = linearised_psf_modes(plant_parameters(values), (50, 100), (0.8, 0.5))[0]
    assert found and found[0][0] == pytest.approx(first_clamped[0], rel=0.02)
    assert abs(found[0][0] - first_clamped[0]) < abs(found[0][0] - first_psf[0]) / 4


def test_every_scenario_draws_its_runs_in_distinct_colours():
    from ftlm_analysis.figures import STYLE

    for name, scenario in SCENARIOS.items():
        colours = [STYLE[run]["color"] for run in scenario.runs]
        assert len(colours) == len(set(colours)), (name, colours)


def test_a_metric_neither_run_has_is_not_applicable_and_keeps_every_field():
    psf, ft = _metrics(1.0), _metrics(0.5)
    for w in WINDOWS_S:   # a reference that never rests (a sine): no steady state in either run
        for key in ("tracking_error_steady_state_deg", "vibration_steady_state_deg",
                    "vibration_steady_state_peak_to_peak_deg"):
            psf[window_key(key, w)] = ft[window_key(key, w)] = [math.nan, math.nan]
    entries = evaluate(PAPER_CLAIMS, {"a": ft, "b": psf}, "a", "b")
    na = [e for e in entries if e["window_s"] is not None]
    assert na and all(e["verdict"] == ["n/a", "n/a"] and e["ratio"] == [None, None] and len(e["floor"]) == 2
                      for e in na)
    counts = count(summarise(entries))
    assert counts["n/a"] == 6 and counts["win"] == 6 and "6 not applicable" in headline(summarise(entries))
