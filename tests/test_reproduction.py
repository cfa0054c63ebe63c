"""The issue-5 targets (with issue 15's max tracking error, windows and floors) on shortened in-process runs (one square-wave edge and the plateau after it:
the first half-period, 5 s; a run cut mid-plateau would put the steady-state window inside the
transient): fixed-time best variant against PSF, for both scenarios.

* paper-simulation: parameter set tuned-simulation against PSF of paper-simulation (ideal plant).
* virtual-rig: parameter set tuned-virtual-rig against PSF of virtual-rig (Section 5.2 gains), both on
  the rig's plant (encoder quantisation, seeded strain-gauge noise, vendor velocity filters,
  saturation, the rig's deadzone reading), the controllers fed the measured outputs.
"""
import numpy as np
import pytest

from ftlm_analysis.closed_loop import simulate
from ftlm.studies.compare import evaluate_targets
from ftlm_analysis.metrics import WINDOWS_S, run_metrics
from ftlm_controller import FixedTimeGains, PSFController, PSFGains, ReferenceGenerator, ReferenceParams
from ftlm_controller.variants import make_fixed_time
from ftlm_plant import Plant
from ftlm_plant.parameters import parameters_from_dict
from ftlm.parameter_sets import PARAMETER_SETS

PSF_NAMES = ("K1_1", "K1_2", "K2_1", "K2_2")


def _controller_values(name):
    return {k.split(".", 1)[1]: v for k, v in PARAMETER_SETS[name].items() if k.startswith("controller.")}


def _plant(name):
    values = {k.split(".", 1)[1]: v for k, v in PARAMETER_SETS[name].items() if k.startswith("plant.")}
    if "saturation_enabled" in values:
        values["saturation_enabled"] = bool(values["saturation_enabled"])
    return Plant(parameters_from_dict(values))


def _metrics(controller, plant, k_b, stop=5.0):
    out = simulate(controller, plant, ReferenceGenerator(ReferenceParams.plain()), stop, 1e-3)
    pair = lambda f: np.vstack([out[f.format(1)], out[f.format(2)]])
    return run_metrics(out["time"], pair("theta{}"), pair("theta{}_ref"), pair("dtheta{}_ref"),
                       pair("alpha{}"), pair("tau{}"), k_b=k_b)


def _short_runs(tuned_set, paper_set):
    values = _controller_values(tuned_set)
    variant = dict(variant=int(values.pop("variant")), beta=(values.pop("beta_1"), values.pop("beta_2")),
                   gamma=(values.pop("gamma_1"), values.pop("gamma_2")))
    gains = FixedTimeGains.from_dict({k: v for k, v in values.items() if k not in PSF_NAMES})
    k_b = [gains.k_b_1, gains.k_b_2]
    ft = make_fixed_time(gains, **variant)
    law_f1 = []
    compute = ft.compute

    def recording(*args, **kwargs):
        tau = compute(*args, **kwargs)
        law_f1.append(ft.f1)
        return tau

    ft.compute = recording
    ft_metrics = _metrics(ft, _plant(tuned_set), k_b)
    ft_metrics["barrier_margin_law_min_rad"] = [float(min(k_b[j] - abs(f[j]) for f in law_f1)) for j in range(2)]
    psf_values = _controller_values(paper_set)
    psf = PSFController(PSFGains(**{k: psf_values[k] for k in PSF_NAMES}))
    psf_metrics = _metrics(psf, _plant(paper_set), k_b)
    return {"fixed_time": ft_metrics, "psf": psf_metrics}


@pytest.fixture(scope="module")
def short_runs():
    return _short_runs("tuned-simulation", "paper-simulation")


def _by_target(targets):
    return {(t["target"], t["window_s"]): t for t in targets}


def test_paper_simulation_variant_wins_only_in_the_2_s_window_and_loses_max_error(short_runs):
    """What docs/reproduction.md states about the tuned variant against PSF, on a short run:
    it loses max tracking error; its >= 60 % lower steady-state error holds for 1 and 2 s
    windows and not for all four; vibration RMS, settling, peak torque and barrier hold."""
    targets = _by_target(evaluate_targets("paper-simulation", short_runs))
    assert targets[("max tracking error lower", None)]["outcome"] == ["loss", "loss"]
    steady = [all(targets[("steady-state tracking error >= 60 % lower", w)]["holds"]) for w in WINDOWS_S]
    assert steady[:2] == [True, True] and not all(steady)
    for name in ("vibration RMS no higher", "vibration settling time no higher", "peak torque <= 1.25 x",
                 "abs(f1) < k_b at every step (the law's f1)"):
        assert all(targets[(name, None)]["holds"]), name


def test_virtual_rig_variant_targets_hold_only_in_the_2_s_window():
    runs = _short_runs("tuned-virtual-rig", "virtual-rig")
    targets = _by_target(evaluate_targets("virtual-rig", runs))
    assert targets[("max tracking error lower", None)]["outcome"] == ["loss", "loss"]
    for name in ("steady-state tracking error >= 60 % lower", "steady-state vibration >= 30 % lower"):
        holds = {w: all(targets[(name, w)]["holds"]) for w in WINDOWS_S}
        assert holds[2.0] and not all(holds.values()), (name, holds)
    # the 1 s window's vibration difference is within the strain gauge's noise: a tie, not a win
    assert targets[("steady-state vibration >= 30 % lower", 1.0)]["outcome"] == ["tie", "tie"]
    # the hub error stays inside the barrier on the rig too
    assert min(runs["fixed_time"]["barrier_margin_min_rad"]) > 0.0
    assert min(runs["fixed_time"]["barrier_margin_law_min_rad"]) > 0.0


def test_the_rig_sets_share_the_plant_and_keep_the_papers_psf_gains():
    rig, tuned = PARAMETER_SETS["virtual-rig"], PARAMETER_SETS["tuned-virtual-rig"]
    assert {k: v for k, v in rig.items() if k.startswith("plant.")} == \
        {k: v for k, v in tuned.items() if k.startswith("plant.")}
    assert [rig[f"controller.{k}"] for k in PSF_NAMES] == [80.0, 160.0, 1.0, 2.0]
    experiment = PARAMETER_SETS["paper-experiment"]
    assert {k: v for k, v in rig.items() if k.startswith("controller.")} == \
        {k: v for k, v in experiment.items() if k.startswith("controller.")}
