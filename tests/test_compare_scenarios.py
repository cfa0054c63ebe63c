"""ftlm compare's shaped scenarios: the law as written against PSF, each on the shaper of its own loop and
both on the same shaper, scored on the paper's claims.

Each scenario is run once per session through the real command (FMUs, our master, 20 s); the
tests read its metrics.json.
"""
import json
import math

import pytest

from ftlm.cli import main
from ftlm.studies.compare import GENERALISATION_REFERENCE, SCENARIOS
from ftlm_analysis.claims import PAPER_CLAIMS
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm_analysis.metrics import WINDOWS_S
from ftlm_controller.reference import ReferenceParams
from session_cache import shared


@pytest.fixture(scope="session")
def compared(built_products, tmp_path_factory):
    """``compared(scenario)`` -> the metrics.json of ``ftlm compare --scenario scenario``, run once
    per session for every xdist worker."""
    build_dir = built_products["FTLM"].parent

    def run(scenario, out):
        assert main(["compare", "--scenario", scenario, "--build-dir", str(build_dir),
                     "--output-dir", str(out), "--quiet"]) == 0
        return json.loads((out / "metrics.json").read_text())

    return lambda scenario: shared(tmp_path_factory, f"compare-{scenario}", lambda out: run(scenario, out))


def _verdicts(comparison):
    return {r["target"]: r["verdict"] for r in comparison["summary"]}


@pytest.mark.parametrize("scenario", ["shaped", "virtual-rig-shaped"])
def test_shaped_scenarios_score_every_claim_with_each_controllers_own_shaper_first(compared, scenario):
    document = compared(scenario)
    pairs = [(c["controller"], c["baseline"]) for c in document["comparisons"]]
    assert pairs == [("fixed_time_as_written", "psf"), ("fixed_time_as_written", "psf_clamped_hub_shaper"),
                     ("fixed_time_as_written_psf_loop_shaper", "psf")]
    runs = SCENARIOS[scenario].runs
    assert runs["psf"].parameter_set.endswith("-psf-loop")                  # PSF's own loop
    assert not runs["fixed_time_as_written"].parameter_set.endswith("-psf-loop")   # clamped hub
    paper = [c.text for c in PAPER_CLAIMS]
    for comparison in document["comparisons"]:
        # the same claim rows for every comparison; the steady-state ones in every window
        assert [r["target"] for r in comparison["summary"]][:len(paper)] == paper
        evaluated = {(t["target"], t["window_s"]) for t in comparison["targets"]}
        for claim in PAPER_CLAIMS:
            windows = WINDOWS_S if "steady_state" in claim.key else (None,)
            assert {(claim.text, w) for w in windows} <= evaluated, claim.text
        counts = comparison["counts"]
        assert sum(counts[k] for k in ("win", "tie", "loss")) == 2 * 6
        # a tie is never reported as a win: the headline counts what the rows say
        ties = sum(v == "tie" for r in comparison["paper_claims"] for v in r["verdict"])
        assert counts["tie"] == ties and f"{ties} ties" in comparison["headline"]
    own = _verdicts(document["comparisons"][0])
    # what the shaper cannot hide: steady-state vibration is under the strain gauge's floor for both
    # (a tie in the 1 s and 2 s windows), the law's max tracking error and vibration are lower
    assert own["steady-state vibration lower"] == ["tie", "tie"]
    ss_vibration = [t for t in document["comparisons"][0]["targets"] if t["target"] == "steady-state vibration lower"]
    assert [t["verdict"] for t in ss_vibration if t["window_s"] in (1.0, 2.0)] == [["tie", "tie"]] * 2
    assert own["max tracking error lower"] == ["win", "win"]
    controllers = document["controllers"]
    for run in runs:
        against = controllers[run]["against_command"]
        delay = controllers[run]["shaper_delay_s"]
        assert all(0.5 < d < 1.5 for d in delay)
        # the shaper's delay is paid in the error against the unshaped command
        assert all(a > s for a, s in zip(against["tracking_error_max_deg"], controllers[run]["tracking_error_max_deg"]))
    assert all(math.isfinite(v) for v in controllers["fixed_time_as_written"]["barrier_margin_law_min_rad"])


def test_on_the_psf_loop_shaper_the_law_no_longer_wins_vibration(compared):
    """Both on the shaper designed for PSF's loop, the law's vibration is no better than PSF's
    (max vibration of link 1 and vibration RMS: not wins), while on its own shaper it wins them."""
    document = compared("shaped")
    own, on_psfs = (_verdicts(document["comparisons"][i]) for i in (0, 2))
    assert own["vibration RMS lower"] == ["win", "win"] and own["max vibration lower"] == ["win", "win"]
    assert "win" not in on_psfs["vibration RMS lower"]
    assert on_psfs["max vibration lower"][0] != "win"


def test_shaped_sets_are_the_papers_sets_with_only_the_reference_changed():
    for shaped, plain in (("shaped", "paper-simulation"), ("virtual-rig-shaped", "virtual-rig"),
                          ("shaped-psf-loop", "paper-simulation"), ("virtual-rig-shaped-psf-loop", "virtual-rig")):
        extra = {k: v for k, v in PARAMETER_SETS[shaped].items() if PARAMETER_SETS[plain].get(k) != v}
        assert extra and all(k.startswith("reference.mode") or k.startswith("reference.ei_") for k in extra)
        params = ReferenceParams.from_dict({k.split(".", 1)[1]: v for k, v in extra.items()})
        assert params.mode1_shaper_1 == params.mode1_shaper_2 == 2     # ZVD on the first mode
        assert params.mode2_shaper_1 == params.mode2_shaper_2 == 1     # ZV on the second


def test_tuned_sets_are_also_scored_on_a_reference_they_were_not_tuned_on():
    tuning = ReferenceParams()   # the tuning runs' reference: the defaults (15 / 10 deg, 10 s)
    other = ReferenceParams.from_dict({k.split(".", 1)[1]: v for k, v in GENERALISATION_REFERENCE})
    for j in (1, 2):
        assert getattr(other, f"amplitude_{j}") != getattr(tuning, f"amplitude_{j}")
        assert getattr(other, f"period_{j}") != getattr(tuning, f"period_{j}")
    for name in ("generalisation", "virtual-rig-generalisation"):
        runs = SCENARIOS[name].runs
        assert {r.parameter_set for r in runs.values()} & {"tuned-simulation", "tuned-virtual-rig"}
        assert all(set(GENERALISATION_REFERENCE) <= set(r.overrides) for r in runs.values())


def test_a_run_too_short_for_a_steady_state_reports_it_as_not_applicable(built_products, tmp_path):
    out = tmp_path / "short"
    assert main(["compare", "--scenario", "shaped", "--build-dir", str(built_products["FTLM"].parent),
                 "--output-dir", str(out), "--stop-time", "0.3", "--quiet"]) == 0
    document = json.loads((out / "metrics.json").read_text())      # JSON: NaN written as null
    assert document["controllers"]["psf"]["vibration_steady_state_2s_deg"] == [None, None]
    verdicts = _verdicts(document["comparisons"][0])
    assert verdicts["steady-state vibration lower"] == ["n/a", "n/a"]
    assert verdicts["max tracking error lower"] == ["win", "win"]
    assert "not applicable" in document["comparisons"][0]["headline"]


def test_the_default_scenario_is_what_every_importer_gets_and_the_command_runs_it_unasked(compared):
    import argparse

    from ftlm.studies.compare import add_arguments
    from ftlm.systems import DEFAULT_SET

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert parser.parse_args([]).scenario == "default"
    runs = SCENARIOS["default"].runs
    # no parameter set on the headline pair: each SSP's default binding, the FMUs' start values
    assert runs["fixed_time_default"].parameter_set is None and runs["psf"].parameter_set is None
    assert runs["psf_own_loop_shaper"].parameter_set == "shaped-psf-loop"
    assert runs["fixed_time_as_written"].parameter_set == "shaped"   # the law as written, same reference
    document = compared("default")
    controllers = document["controllers"]
    assert controllers["fixed_time_default"]["parameter_set"] == controllers["psf"]["parameter_set"] == DEFAULT_SET
    # both default runs are on the one shaped reference (ZVD x ZV: a delay of about 0.93 s)
    delays = [controllers[r]["shaper_delay_s"] for r in ("fixed_time_default", "psf")]
    assert delays[0] == delays[1] and 0.9 < delays[0][0] < 0.95
    pairs = [(c["controller"], c["baseline"]) for c in document["comparisons"]]
    assert pairs == [("fixed_time_default", "psf"), ("fixed_time_default", "psf_own_loop_shaper"),
                     ("fixed_time_as_written", "psf")]
    first = document["comparisons"][0]
    assert sum(first["counts"][k] for k in ("win", "tie", "loss")) == 2 * 6
    # the sampled default and the law as written are different loops (the sampling is applied)
    assert controllers["fixed_time_default"]["torque_peak_Nm"] != controllers["fixed_time_as_written"]["torque_peak_Nm"]


def test_a_run_that_stops_is_named_and_the_others_are_still_scored(built_products, tmp_path, capsys):
    # at 2 ms the law as written reaches its barrier (t = 0.324 s); the default and PSF complete
    out = tmp_path / "two-ms"
    assert main(["compare", "--scenario", "default", "--build-dir", str(built_products["FTLM"].parent),
                 "--output-dir", str(out), "--step-size", "0.002", "--stop-time", "1", "--quiet"]) == 1
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith("ftlm: error: compare default: fixed_time_as_written did not complete")
    assert str(out / "metrics.md") in error
    document = json.loads((out / "metrics.json").read_text())
    assert set(document["failed_runs"]) == {"fixed_time_as_written"}
    assert "fixed_time_as_written" not in document["controllers"]
    scored = {(c["controller"], c["baseline"]) for c in document["comparisons"]}
    assert ("fixed_time_default", "psf") in scored and all("fixed_time_as_written" not in pair for pair in scored)
    assert (out / "fixed_time_default.csv").is_file() and (out / "fig3_tracking.png").is_file()
