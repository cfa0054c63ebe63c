"""ftlm compare's issue-15 scenarios: the law as written against PSF, both on the shaped reference.

Each scenario is run once per session through the real command (FMUs, our master, 20 s); the
tests read its metrics.json.
"""
import json
import math

import pytest

from ftlm.cli import main
from ftlm.studies.compare import GENERALISATION_REFERENCE, SCENARIOS, TARGETS
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm_analysis.metrics import WINDOWS_S
from ftlm_controller.reference import ReferenceParams


@pytest.fixture(scope="session")
def compared(built_products, tmp_path_factory):
    build_dir = built_products["FTLM"].parent
    cache = {}

    def get(scenario):
        if scenario not in cache:
            out = tmp_path_factory.mktemp(scenario)
            assert main(["compare", "--scenario", scenario, "--build-dir", str(build_dir),
                         "--output-dir", str(out), "--quiet"]) == 0
            cache[scenario] = json.loads((out / "metrics.json").read_text())
        return cache[scenario]

    return get


@pytest.mark.parametrize("scenario", ["shaped", "virtual-rig-shaped"])
def test_the_law_as_written_beats_psf_on_the_shaped_reference(compared, scenario):
    document = compared(scenario)
    (comparison,) = document["comparisons"]
    assert (comparison["controller"], comparison["baseline"]) == ("fixed_time_as_written", "psf")
    failed = [(t["target"], t["window_s"], t.get("ratio"), t.get("outcome")) for t in comparison["targets"]
              if not all(t["holds"])]
    assert failed == [] and document["all_targets_hold"]
    # every target of the list was evaluated, the steady-state one for every window
    evaluated = {(t["target"], t["window_s"]) for t in comparison["targets"]}
    for text, key, _, _ in TARGETS["paper"]:
        windows = WINDOWS_S if "steady_state" in key else (None,)
        assert {(text, w) for w in windows} <= evaluated, text
    # both runs are on the same shaped reference; errors are also reported against the command
    controllers = document["controllers"]
    for run in ("psf", "fixed_time_as_written"):
        against = controllers[run]["against_command"]
        delay = controllers[run]["shaper_delay_s"]
        assert all(0.5 < d < 1.5 for d in delay)
        # the shaper's delay is paid in the error against the unshaped command
        assert all(a > s for a, s in zip(against["tracking_error_max_deg"],
                                         controllers[run]["tracking_error_max_deg"]))
    assert all(math.isfinite(v) for v in controllers["fixed_time_as_written"]["barrier_margin_law_min_rad"])


def test_shaped_sets_are_the_papers_sets_with_only_the_reference_changed():
    for shaped, plain in (("shaped", "paper-simulation"), ("virtual-rig-shaped", "virtual-rig")):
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
