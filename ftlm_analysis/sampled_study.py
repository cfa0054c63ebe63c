"""The sampled-data fixed-time law against PSF, in the in-process loop: tracking, vibration, peak
torque and torque chatter, TV(tau) = sum_k |tau_k+1 - tau_k| over the run.

The numbers docs/controller.md quotes ("Sampled data") come from :func:`study` and
:func:`nominal_model_study`, printed by ``bench/sampled_law.py`` (which also takes the ``shaped``
parameter set's reference). Every run is the in-process loop of :mod:`ftlm_analysis.closed_loop`
with the master's coupling (Gauss-Seidel or Jacobi: the one-step delay libcosim, fmpy.ssp, Ecos and
CoFmuPy add), 20 s, the plant's defaults, the paper's Section 4.1 gains for both controllers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ftlm_controller import FixedTimeGains, PSFController, PSFGains, ReferenceGenerator, SampledData
from ftlm_controller.variants import make_fixed_time
from ftlm_plant import Plant

from .closed_loop import simulate

__all__ = ["CaseResult", "run_case", "study", "nominal_model_study", "markdown"]


@dataclass(frozen=True)
class CaseResult:
    """One 20 s run: per joint (joint 1, joint 2) unless said otherwise."""

    controller: str
    reference: str
    coupling: str
    step: float
    completed: bool
    failure: str             # '' or why the run stopped (with the time where the controller says it)
    e_max_deg: tuple         # max |theta - theta_ref| (the reference the controller tracks)
    vibration_max_deg: tuple  # max |alpha|
    tau_peak: tuple          # max |tau| [N.m]
    tv_tau: tuple            # sum |tau_k+1 - tau_k| [N.m]


def _metrics(r) -> dict:
    pair = lambda name: np.vstack([r[name.format(1)], r[name.format(2)]])
    tau = pair("tau{}")
    return dict(e_max_deg=tuple(np.degrees(np.abs(pair("theta{}") - pair("theta{}_ref")).max(axis=1))),
                vibration_max_deg=tuple(np.degrees(np.abs(pair("alpha{}")).max(axis=1))),
                tau_peak=tuple(np.abs(tau).max(axis=1)), tv_tau=tuple(np.abs(np.diff(tau, axis=1)).sum(axis=1)))


def run_case(name: str, make_controller, reference_name: str, reference_params, step: float, coupling: str,
             stop: float = 20.0, plant_factory=Plant) -> CaseResult:
    """Run one case; a controller that raises (barrier violation, non-finite torque) is a failed run."""
    try:
        r = simulate(make_controller(), plant_factory(), ReferenceGenerator(reference_params), stop, step,
                     coupling=coupling)
    except (ValueError, ArithmeticError) as error:
        nan = (math.nan, math.nan)
        return CaseResult(name, reference_name, coupling, step, False, str(error).split(";")[0][:160],
                          nan, nan, nan, nan)
    return CaseResult(name, reference_name, coupling, step, True, "", **_metrics(r))


def fixed_time(sampling: SampledData, gains: FixedTimeGains | None = None):
    return lambda: make_fixed_time(gains or FixedTimeGains(), sampling=sampling)


def psf():
    return lambda: PSFController(PSFGains())


DEFAULT_CONTROLLERS = {
    "FT implicit + delay (default)": fixed_time(SampledData()),
    "FT implicit, no delay": fixed_time(SampledData(computation_delay=0)),
    "FT as written": fixed_time(SampledData.as_written()),
    "PSF": psf(),
}


def study(references: dict, steps=(1e-3, 2e-3, 4e-3), couplings=("gauss-seidel", "jacobi"),
          controllers: dict | None = None, stop: float = 20.0, log=None) -> list:
    """Every controller x reference (name -> ReferenceParams) x step x coupling."""
    rows = []
    for ref_name, params in references.items():
        for step in steps:
            for coupling in couplings:
                for name, make in (controllers or DEFAULT_CONTROLLERS).items():
                    rows.append(run_case(name, make, ref_name, params, step, coupling, stop))
                    if log:
                        log(rows[-1])
    return rows


def nominal_model_study(reference_params, scales=((0.7, 0.7), (1.3, 1.3), (0.7, 1.0), (1.3, 1.0)),
                        steps=(1e-3, 2e-3), couplings=("gauss-seidel", "jacobi"), stop: float = 20.0,
                        log=None) -> list:
    """The default sampling with the nominal (J_n, B_n) scaled by (s_J, s_B) on both joints."""
    rows = []
    base = SampledData()
    for s_J, s_B in scales:
        sampling = SampledData.from_dict({
            "nominal_inertia_1": s_J * base.nominal_inertia_1, "nominal_inertia_2": s_J * base.nominal_inertia_2,
            "nominal_damping_1": s_B * base.nominal_damping_1, "nominal_damping_2": s_B * base.nominal_damping_2})
        for step in steps:
            for coupling in couplings:
                rows.append(run_case(f"FT default, J_n x {s_J:g}, B_n x {s_B:g}", fixed_time(sampling), "plain",
                                     reference_params, step, coupling, stop))
                if log:
                    log(rows[-1])
    return rows


def _pair(values, fmt="{:.2f}"):
    return "/".join(fmt.format(v) for v in values)


def markdown(rows) -> str:
    """The rows as a markdown table (joint 1/joint 2 in every cell)."""
    out = ["| controller | reference | coupling | h (ms) | completes | e_max (deg) | vib max (deg) | "
           "tau peak (N.m) | TV(tau) (N.m) |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        done = "yes" if r.completed else f"no: {r.failure}"
        out.append(f"| {r.controller} | {r.reference} | {r.coupling} | {r.step * 1e3:g} | {done} | "
                   f"{_pair(r.e_max_deg)} | {_pair(r.vibration_max_deg)} | {_pair(r.tau_peak)} | "
                   f"{_pair(r.tv_tau, '{:.0f}')} |")
    return "\n".join(out)
