"""``ftlm sweep --preset settling``: is the settling time independent of the initial error?

Runs: the initial tracking error e0 = f k_b (both joints, the same fraction f
of each joint's barrier k_b_i) for ``points`` fractions from 5 % to 95 %, set
through the plant's initial hub angles ``plant.theta{1,2}_0 = f k_b_i`` with a
constant zero reference (``reference.amplitude_{1,2} = 0``), on the
fixed-time SSP and on the PSF SSP, same parameter set.

Settling time (per joint): ``tracking_settling_time_s`` of
:mod:`ftlm_analysis.metrics` with band ``band_deg`` (default 0.5 deg): the
time after which |theta_i - theta_ref_i| stays within the band until the end
of the run (the reference never moves, so t = 0 is the only transition).  A
run whose last sample is still outside the band is "not settled" (its value
is the run length).  The system's settling time is the max over both joints.

The bound: T_max of eqs. 54/67 (``ftlm_controller.settling``) from the
fixed-time gains of the parameter set and lambda_max(J) = the largest
eigenvalue of the plant's 4x4 mass matrix M(q) over psi = theta2 + alpha2 in
[0, 2 pi) (plant parameters: defaults + the set's plant values).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ftlm_io.atomic import replacing, write_text
from ftlm_io.version import generation_tool
from ftlm_io.errors import FtlmError
from ftlm_batch.spec import RunSpec, SweepSpec, check_run_count, run_id

__all__ = ["settling_spec", "settling_runs", "analyse", "write_settling_outputs", "lambda_max_J", "t_max_bound"]

CONTROLLERS = {"FTLM": "fixed-time", "FTLM_PSF": "PSF"}


def settling_spec(build_dir=Path("build"), output=Path("results/sweep-settling"), parameter_set="paper-simulation",
                  stop_time=10.0, step_size=1e-3, band_deg=0.5) -> SweepSpec:
    spec = SweepSpec(source="preset settling", ssps=[Path(build_dir) / "FTLM.ssp", Path(build_dir) / "FTLM_PSF.ssp"],
                     parameter_set=parameter_set, stop_time=float(stop_time), step_size=float(step_size),
                     output=Path(output), band_deg=float(band_deg))
    spec.fixed = {"reference.amplitude_1": 0.0, "reference.amplitude_2": 0.0}
    spec.label_keys = ("initial_error_fraction", "plant.theta1_0", "plant.theta2_0")
    return spec


def _k_b(parameter_set):
    from ..parameter_sets import PARAMETER_SETS

    if parameter_set not in PARAMETER_SETS:
        raise FtlmError(f"--parameters {parameter_set!r}: the settling preset needs one of {', '.join(PARAMETER_SETS)}")
    v = PARAMETER_SETS[parameter_set]
    return v["controller.k_b_1"], v["controller.k_b_2"]


def fractions(points: int, low=0.05, high=0.95) -> list[float]:
    if points < 2:
        raise FtlmError(f"--points {points}: need at least 2 initial errors")
    return [round(float(f), 6) for f in np.linspace(low, high, points)]


def settling_runs(spec: SweepSpec, points: int) -> list[RunSpec]:
    check_run_count(points * len(spec.ssps), f"--points {points}")   # before anything is allocated
    k_b = _k_b(spec.parameter_set)
    runs = []
    for gi, f in enumerate(fractions(points)):
        th = {"plant.theta1_0": f * k_b[0], "plant.theta2_0": f * k_b[1]}
        for ssp in spec.ssps:
            overrides = {**spec.fixed, **th}
            labels = {"initial_error_fraction": f, **th}
            runs.append(RunSpec(index=len(runs), run_id=run_id(ssp, spec, overrides), ssp=ssp,
                                controller=ssp.stem, grid_index=gi, sample=-1, values={}, overrides=overrides,
                                labels=labels))
    return runs


def lambda_max_J(parameter_set) -> float:
    from ftlm_plant.dynamics import mass_matrix, model_constants
    from ftlm_plant.parameters import parameters_from_dict

    from ..parameter_sets import PARAMETER_SETS

    plant = {k.split(".", 1)[1]: v for k, v in PARAMETER_SETS[parameter_set].items() if k.startswith("plant.")}
    c = model_constants(parameters_from_dict(plant))
    return max(float(np.linalg.eigvalsh(mass_matrix([0.0, 0.0, psi, 0.0], c))[-1])
               for psi in np.linspace(0.0, 2 * math.pi, 361))


def t_max_bound(parameter_set):
    from ftlm_controller import FixedTimeGains, fixed_time_settling_bound
    from ftlm_controller.gains import fixed_time_gains_from_dict

    from ..parameter_sets import PARAMETER_SETS

    names = {f for f in FixedTimeGains().as_dict()}
    gains = fixed_time_gains_from_dict({k.split(".", 1)[1]: v for k, v in PARAMETER_SETS[parameter_set].items()
                                        if k.startswith("controller.") and k.split(".", 1)[1] in names})
    lam = lambda_max_J(parameter_set)
    return fixed_time_settling_bound(gains, lam), lam


def analyse(rows: list[dict], stop_time: float, step_size: float) -> dict:
    """controller -> {fractions, per-joint settling, system settling, settled flags, failures}."""
    out = {}
    for ctrl in sorted({r["controller"] for r in rows}):
        mine = sorted((r for r in rows if r["controller"] == ctrl), key=lambda r: r["initial_error_fraction"])
        d = {"fraction": [], "t1": [], "t2": [], "t": [], "settled": [], "failed": []}
        for r in mine:
            f = r["initial_error_fraction"]
            if r["status"] != "ok":
                d["failed"].append((f, r["status"], r.get("error") or ""))
                continue
            t1, t2 = r["tracking_settling_time_s_1"], r["tracking_settling_time_s_2"]
            d["fraction"].append(f)
            d["t1"].append(t1)
            d["t2"].append(t2)
            d["t"].append(max(t1, t2))
            d["settled"].append(max(t1, t2) < stop_time - step_size / 2)
        out[ctrl] = d
    return out


def verdict(analysis: dict, T_max: float, band_deg: float) -> tuple[str, list[str]]:
    """A one-line verdict and the per-controller lines behind it."""
    lines = []
    ft = analysis.get("FTLM")
    for ctrl, d in analysis.items():
        name = CONTROLLERS.get(ctrl, ctrl)
        if not d["t"]:
            lines.append(f"{name}: no successful run")
            continue
        t = np.array(d["t"])
        f = np.array(d["fraction"])
        settled = np.array(d["settled"])
        corr = float(np.corrcoef(f, t)[0, 1]) if len(t) > 2 and np.ptp(t) > 0 else 0.0
        lines.append(
            f"{name}: settling time into +-{band_deg:g} deg {t.min():.3g}..{t.max():.3g} s over e0 = "
            f"{100 * f.min():.0f}..{100 * f.max():.0f} % of k_b ({len(t)} ok runs, {int((~settled).sum())} not settled "
            f"within the run, {len(d['failed'])} failed); max/min = {t.max() / max(t.min(), 1e-12):.3g}, "
            f"correlation with e0 = {corr:+.2f}")
        for fr, status, err in d["failed"]:
            lines.append(f"{name}: e0 = {100 * fr:.0f} % k_b: {status}: {err}")
    if not ft or not ft["t"]:
        return "no verdict: no successful fixed-time run", lines
    t = np.array(ft["t"])
    holds = bool(np.all(np.array(ft["settled"])) and t.max() <= T_max)
    spread = t.max() / max(t.min(), 1e-12)
    flat = spread <= 1.5
    text = (f"fixed-time: {'every ok run settled below' if holds else 'NOT every run settled below'} the bound "
            f"T_max = {T_max:.4g} s (max {t.max():.3g} s); the settling time "
            f"{'is roughly independent of' if flat else 'depends on'} the initial error "
            f"({t.min():.3g}..{t.max():.3g} s, x{spread:.3g} over the range"
            + (f"; {len(ft['failed'])} initial error(s) failed" if ft["failed"] else "") + ")")
    return text, lines


def write_settling_outputs(rows, spec: SweepSpec, points: int) -> dict:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    bound, lam = t_max_bound(spec.parameter_set)
    a = analyse(rows, spec.stop_time, spec.step_size)
    text, lines = verdict(a, bound.T_max, spec.band_deg)

    fig = Figure(figsize=(8, 5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    style = {"FTLM": ("tab:red", "fixed-time"), "FTLM_PSF": ("tab:blue", "PSF")}
    for ctrl, d in a.items():
        colour, label = style.get(ctrl, ("k", ctrl))
        f = 100 * np.array(d["fraction"])
        if len(f):
            ax.plot(f, d["t1"], "o-", color=colour, label=f"{label}, joint 1")
            ax.plot(f, d["t2"], "s--", color=colour, alpha=0.6, label=f"{label}, joint 2")
            ns = ~np.array(d["settled"])
            if ns.any():
                ax.plot(f[ns], np.array(d["t"])[ns], "x", color="k", ms=10, label=f"{label}: not settled")
        for fr, _, _ in d["failed"]:
            ax.axvline(100 * fr, color=colour, ls=":", alpha=0.5)
    ax.axhline(bound.T_max, color="tab:red", ls="-.", label=f"T_max bound (eqs. 54/67) = {bound.T_max:.3g} s")
    ax.set_yscale("log")
    ax.set_xlabel("initial tracking error e0 [% of k_b] (both joints)")
    ax.set_ylabel(f"settling time into +-{spec.band_deg:g} deg [s]")
    ax.set_title(f"Settling time vs initial error ({spec.parameter_set}, {spec.stop_time:g} s runs)\n"
                 "dotted vertical: run failed at that e0", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    figure = spec.output / "settling_time.png"
    with replacing(figure) as tmp:
        fig.savefig(tmp, dpi=110)

    md = [f"# Settling preset: {spec.parameter_set}", "",
          f"**Verdict:** {text}", "",
          f"Runs: {points} initial errors e0 = 5..95 % of k_b (both joints), constant zero reference, "
          f"{spec.stop_time:g} s at h = {spec.step_size:g} s; band +-{spec.band_deg:g} deg.",
          f"Bound: T_max = {bound.T_max:.4g} s (phi1 = {bound.phi1:.4g}, phi2 = {bound.phi2:.4g}, Lambda = "
          f"{bound.Lambda:g}, lambda_max(J) = {lam:.4g} kg m^2 over the workspace).", ""]
    md += [f"* {line}" for line in lines]
    md += ["", "| e0 [% k_b] | controller | joint 1 [s] | joint 2 [s] | settled |", "|---|---|---|---|---|"]
    for ctrl, d in a.items():
        for f, t1, t2, s in zip(d["fraction"], d["t1"], d["t2"], d["settled"]):
            md.append(f"| {100 * f:.1f} | {CONTROLLERS.get(ctrl, ctrl)} | {t1:.4g} | {t2:.4g} | {'yes' if s else 'no'} |")
        for f, status, _ in d["failed"]:
            md.append(f"| {100 * f:.1f} | {CONTROLLERS.get(ctrl, ctrl)} | {status} | {status} | no |")
    md.append(f"\n![settling time](settling_time.png)\n")
    md.append(f"Written by {generation_tool()}.\n")
    report = spec.output / "settling.md"
    write_text(report, "\n".join(md))
    return {"verdict": text, "lines": lines, "figure": figure, "report": report, "T_max": bound.T_max,
            "analysis": a, "lambda_max_J": lam}
