"""The paper-simulation targets of issue 5 on a shortened in-process run (one square-wave edge and the
plateau after it: the first half-period, 5 s; a run cut mid-plateau would put the steady-state window inside the transient): fixed-time best variant (parameter set tuned-simulation) against PSF."""
import numpy as np
import pytest

from ftlm_analysis.closed_loop import simulate
from ftlm_analysis.compare import evaluate_targets
from ftlm_analysis.metrics import run_metrics
from ftlm_controller import FixedTimeGains, PSFController, PSFGains, ReferenceGenerator
from ftlm_controller.variants import make_fixed_time
from ftlm_plant import Plant
from ssp.parameter_sets import PARAMETER_SETS


def _controller_values(name):
    return {k.split(".", 1)[1]: v for k, v in PARAMETER_SETS[name].items() if k.startswith("controller.")}


def _metrics(controller, k_b, stop=5.0):
    out = simulate(controller, Plant(), ReferenceGenerator(), stop, 1e-3)
    pair = lambda f: np.vstack([out[f.format(1)], out[f.format(2)]])
    m = run_metrics(out["time"], pair("theta{}"), pair("theta{}_ref"), pair("dtheta{}_ref"),
                    pair("alpha{}"), pair("tau{}"), k_b=k_b)
    return m, controller


@pytest.fixture(scope="module")
def short_runs():
    values = _controller_values("tuned-simulation")
    variant = dict(variant=int(values.pop("variant")), beta=(values.pop("beta_1"), values.pop("beta_2")),
                   gamma=(values.pop("gamma_1"), values.pop("gamma_2")))
    gains = FixedTimeGains.from_dict({k: v for k, v in values.items() if not k.startswith("K1_") and not k.startswith("K2_")})
    k_b = [gains.k_b_1, gains.k_b_2]
    ft = make_fixed_time(gains, **variant)
    law_f1 = []
    compute = ft.compute

    def recording(*args, **kwargs):
        tau = compute(*args, **kwargs)
        law_f1.append(ft.f1)
        return tau

    ft.compute = recording
    ft_metrics, _ = _metrics(ft, k_b)
    ft_metrics["barrier_margin_law_min_rad"] = [float(min(k_b[j] - abs(f[j]) for f in law_f1)) for j in range(2)]
    psf_metrics, _ = _metrics(PSFController(PSFGains()), k_b)
    return {"fixed_time": ft_metrics, "psf": psf_metrics}


def test_paper_simulation_targets_hold_on_a_short_run(short_runs):
    targets = evaluate_targets("paper-simulation", short_runs)
    assert len(targets) == 6
    failed = [(t["target"], t["values"]) for t in targets if not all(t["holds"])]
    assert failed == []
