"""How the ``robust-simulation`` and ``robust-shaped`` parameter sets were found: one
search, parameterised (``SEARCHES``), that never sees the paper's reference.

    .venv/bin/python -m ftlm.studies.robust_tuning search [--for robust-simulation | robust-shaped] [--seed 1]
    .venv/bin/python -m ftlm.studies.robust_tuning score [--set robust-simulation | robust-shaped]

Goal: a fixed-time set that completes under Jacobi coupling (the one-step torque delay of
libcosim and fmpy's simulate_ssp) at h = 1 and 2 ms with the law's |f1| inside k_b, and
meets the paper-simulation targets of ``ftlm compare`` against PSF under either coupling
(``robust-simulation``'s search scored them as they were then, ``SEARCH_TARGETS``; ``score``
and ``robust-shaped``'s search use the current ftlm/studies/compare.py ``TARGETS``).

Rule: a set is never tuned on the run that scores it. ``search`` scores candidates only on
``TUNING_REFERENCES``, square waves with other amplitudes and periods than the paper's
(15 / 10 deg, 10 s), one period each; ``score`` then evaluates the result on the paper's
reference over 20 s (through the set's shaper if it has one), which the search never ran.

``search --for robust-simulation`` (the defaults: 250 random draws, 400 ES steps): from the
paper's Section 4.1 gains (``paper-simulation``) with the law fed the composite output
(variant 1, ftlm_controller.variants) at beta = gamma = 0, i.e. the law as written, on the
plain tuning references, cases ``CASES`` (GS 1 ms, Jacobi 1 and 2 ms), cost on
``SEARCH_TARGETS``. Result (seed 1): J = 1.001, shipped as ``robust-simulation``.

``search --for robust-shaped`` (0 random draws, ``SHAPED_ITERATIONS`` ES
steps): from ``robust-simulation``'s values, on the SHAPED tuning references (each passed
through the shaper ``parameter_sets.matching_shaper`` matches to the plant, the one of the
``shaped`` set; PSF on the same shaped reference), cases ``SHAPED_CASES`` (GS and Jacobi at 1
and 2 ms), cost on the current targets with ``compare.evaluate_targets``' rules (every
steady-state window of metrics.WINDOWS_S, the resolution floors at the case's step, ties;
:func:`target_cost`). Result (seed 1, 150 ES steps, 859 runs, 499 s on one core): J = 0.7613
(the shipped values, rounded to 4 significant digits, also 0.7613), every target holding on each
tuning reference on its own too, not only on the mean; the closest to its bound: joint 2's peak
torque (0.95 x PSF's against 1.25) and joint 1's vibration settling time (0.76 x). Shipped as
``robust-shaped``; ``score --set robust-shaped`` on the paper's shaped reference, run once
afterwards: every target holds in every case (docs/ssp.md, "Which set FTLM.ssp binds").

The ES: a (1+1) evolution strategy (fixed seed, 1/5 success rule). Free: beta_i and gamma_i
per joint (as offsets from the start set's), and one multiplier each, shared by both joints, on
K11, K12, K21, K22, Gamma (= Gamma_tau), sigma (= sigma_tau), mu, vartheta1 and vartheta2 of the
start set. k_b, the RBF widths, the plant and PSF stay the paper's. Why the composite output can
help under a delay: the law's velocity feedback -(1 / (2 (k_b^2 - f1^2)) + 1) f2 has a floor set
by k_b alone (4.1 N m s/rad at joint 2, whose hub inertia is 0.003 kg m^2); with
y' = theta' + (beta + gamma) alpha' the torque's high-frequency path to the fed rate is scaled by
1 - (beta + gamma) (the hub and the deflection respond to torque with opposite signs), which is
what a one-step delay makes critical. The search decides the values.

Cost J of a candidate (lower is better; J <= 1: every target met in every case, on the
tuning references' geometric mean): per case, target (and window) and joint, the geometric
mean over the tuning references of a ratio that is <= 1 where the target holds (value / bound
of the ratio to PSF run on the same reference, coupling and step; for the current targets
:func:`target_cost`, which adds the floors; a mean because PSF's steady-state error is a matter
of where the deadzone happens to stop it, 0.08 deg on one reference and 0.42 on another, so one
reference's ratio is noisy), and the worst over the references of (1 - margin / k_b) /
(1 - MARGIN_SHARE) for the law's and the hub's barrier margins (a margin under MARGIN_SHARE k_b
costs more than 1); J is the worst of these. A run that fails (barrier, non-finite state) costs
10 + the share of the run it did not complete. In process (``ftlm_analysis.closed_loop``, whose
Jacobi loop gives the master's floats).
"""
from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass

import numpy as np

from ftlm_analysis.closed_loop import simulate
from ftlm_analysis.metrics import run_metrics

DEG = math.pi / 180.0
#: the targets the search scored: the paper-simulation tuning targets of ftlm compare as they were
#: when it ran (ratio to PSF, 2 s steady-state window); ``score`` uses ftlm compare's current ones
SEARCH_TARGETS = (
    ("tracking_error_steady_state_deg", "ratio<=", 0.4),
    ("vibration_rms_deg", "ratio<=", 1.0),
    ("vibration_settling_time_s", "ratio<=", 1.0),
    ("torque_peak_Nm", "ratio<=", 1.25),
    ("barrier_margin_law_min_rad", "margin>0", 0.0),
    ("barrier_margin_min_rad", "margin>0", 0.0),
)
#: (label, reference parameters, run length): one period each; never the paper's 15 / 10 deg, 10 s
TUNING_REFERENCES = tuple(
    (f"{a1:g} / {a2:g} deg, {period:g} s",
     {"amplitude_1": a1 * DEG, "amplitude_2": a2 * DEG, "period_1": period, "period_2": period}, period)
    for a1, a2, period in ((20, 14, 8.0), (10, 6, 12.0), (12, 16, 9.0), (18, 8, 11.0)))
#: (coupling, step size) of every tuning run
CASES = (("gauss-seidel", 1e-3), ("jacobi", 1e-3), ("jacobi", 2e-3))
#: (coupling, step size) of every tuning run of the shaped search (``SEARCHES["robust-shaped"]``)
SHAPED_CASES = (("gauss-seidel", 1e-3), ("gauss-seidel", 2e-3), ("jacobi", 1e-3), ("jacobi", 2e-3))
SHAPED_ITERATIONS = 150
#: a barrier margin below this share of k_b costs more than 1
MARGIN_SHARE = 0.25
#: free multipliers: name -> the gains they scale (both joints)
MULTIPLIERS = {
    "K11": ("K11",), "K12": ("K12",), "K21": ("K21",), "K22": ("K22",),
    "Gamma": ("Gamma", "Gamma_tau"), "sigma": ("sigma", "sigma_tau"), "mu": ("mu",),
    "vartheta1": ("vartheta1",), "vartheta2": ("vartheta2",),
}
COMPOSITE = ("beta_1", "beta_2", "gamma_1", "gamma_2")
#: the random phase's box: beta, gamma as they are; multipliers log-uniform
BOX = {"beta_1": (-2.0, 1.0), "beta_2": (-2.0, 1.0), "gamma_1": (-1.0, 3.0), "gamma_2": (-1.0, 3.0),
       **{name: (0.05, 5.0) for name in MULTIPLIERS}}


def candidate_values(x: dict, base: str = "paper-simulation") -> dict:
    """The parameter set of candidate ``x`` ({beta_i, gamma_i: value, multiplier name: factor}):
    the multipliers scale the gains of the shipped set ``base``."""
    from ..parameter_sets import PARAMETER_SETS

    start = PARAMETER_SETS[base]
    values = dict(start)
    values["controller.variant"] = 1
    for name in COMPOSITE:
        values[f"controller.{name}"] = float(x.get(name, 0.0))
    for name, gains in MULTIPLIERS.items():
        for gain in gains:
            for j in (1, 2):
                values[f"controller.{gain}_{j}"] = start[f"controller.{gain}_{j}"] * float(x.get(name, 1.0))
    return values


def run_case(values: dict, controller: str, reference: dict, stop: float, coupling: str, step: float) -> dict:
    """Metrics of one in-process run (``controller`` "ft" or "psf"), or {"failed_at": t}."""
    from ftlm_controller.reference import ReferenceGenerator, ReferenceParams

    from .rig_study import make_controllers, make_plant

    ft, psf, k_b = make_controllers(values)
    law = ft if controller == "ft" else psf
    plant = make_plant(values)
    try:
        # what ``reference`` does not state is the plain square wave, as the sets were tuned on (the
        # FMUs' default reference is shaped)
        out = simulate(law, plant, ReferenceGenerator(ReferenceParams.plain(**reference)), stop, step,
                       coupling=coupling)
    except (ValueError, FloatingPointError):   # BarrierViolation is a ValueError; so is a non-finite torque
        return {"failed_at": plant.time}
    pair = lambda f: np.vstack([out[f.format(1)], out[f.format(2)]])
    if not np.all(np.isfinite(pair("theta{}"))):
        return {"failed_at": float(out["time"][np.argmin(np.all(np.isfinite(pair("theta{}")), axis=0))])}
    m = run_metrics(out["time"], pair("theta{}"), pair("theta{}_ref"), pair("dtheta{}_ref"), pair("alpha{}"),
                    pair("tau{}"), k_b=k_b)
    variant = int(values.get("controller.variant", 0))
    beta = [values.get(f"controller.beta_{j}", 0.0) if variant else 0.0 for j in (1, 2)]
    law_f1 = [out[f"theta{j}_measured"] + beta[j - 1] * out[f"alpha{j}_measured"] - out[f"theta{j}_ref"]
              for j in (1, 2)]
    m["barrier_margin_law_min_rad"] = [float(np.min(k_b[j] - np.abs(law_f1[j]))) for j in range(2)]
    m["k_b"] = list(k_b)
    return {k: [float(v) for v in vs] for k, vs in m.items()}


def target_values(ft: dict, psf: dict) -> list[tuple[str, list[float], float, str]]:
    """(metric, per-joint value, bound, kind) of each of ``SEARCH_TARGETS``."""
    out = []
    for key, kind, bound in SEARCH_TARGETS:
        if kind == "ratio<=":
            out.append((key, [ft[key][j] / psf[key][j] if psf[key][j] else math.inf for j in range(2)], bound, kind))
        else:
            out.append((key, list(ft[key]), bound, kind))
    return out


def failure_cost(ft: dict, stop: float) -> float:
    return 10.0 + (1.0 - ft["failed_at"] / stop)


def geometric_mean(values) -> float:
    """Of the positive ``values``: a target's cost over the tuning references."""
    values = list(values)
    return math.exp(sum(map(math.log, values)) / len(values))


def margin_cost(margin: float, k_b: float) -> float:
    """A barrier margin's cost: 1 at MARGIN_SHARE k_b, more below it."""
    return (1.0 - margin / k_b) / (1.0 - MARGIN_SHARE)


def case_cost(fts: list[dict], psfs: list[dict]) -> float:
    """J of one case over the tuning references (every run completed)."""
    per_ref = [target_values(ft, psf) for ft, psf in zip(fts, psfs)]
    worst = 0.0
    for t, (key, _, bound, kind) in enumerate(per_ref[0]):
        for j in range(2):
            if kind == "ratio<=":
                ratios = [max(values[t][1][j], 1e-12) / bound for values in per_ref]
                worst = max(worst, geometric_mean(ratios))
            else:
                worst = max(worst, max(margin_cost(values[t][1][j], ft["k_b"][j])
                                       for values, ft in zip(per_ref, fts)))
    return worst


def shaped_reference(reference: dict) -> dict:
    """``reference`` (ReferenceParams fields) passed through the shaper matched to the plant, as
    ``parameter_sets.matching_shaper`` matches it (every set searched has paper-simulation's plant)."""
    from ..parameter_sets import PAPER_SIMULATION, matching_shaper

    return {**reference, **{k.split(".", 1)[1]: v for k, v in matching_shaper(PAPER_SIMULATION).items()}}


def target_cost(entry: dict, j: int) -> float:
    """A continuous cost of one ``compare.evaluate_targets`` entry on joint ``j`` that is <= 1
    exactly when the entry holds (ours C, theirs B, floor d, bound b):
    "lower": (C + d) / B; "ratio<=", b < 1: max(C / (b B), (C + d) / B); "ratio<=", b >= 1:
    min(C / (b B), (C - d) / B) (a tie also holds). Non-finite: 100."""
    ours, theirs, floor, bound = entry["values"][j], entry["baseline_values"][j], entry["floor"][j], entry["bound"]
    if ours is None or theirs is None or not (math.isfinite(ours) and math.isfinite(theirs)) or abs(ours) >= 1e299:
        return 100.0
    base = max(theirs, 1e-9)
    if entry["kind"] == "lower":
        cost = (ours + floor) / base
    elif bound < 1.0:
        cost = max(ours / (bound * base), (ours + floor) / base)
    else:
        cost = min(ours / (bound * base), (ours - floor) / base)
    return max(cost, 1e-6)


@dataclass(frozen=True)
class Search:
    """One search of this module: where it starts, what it runs, what it scores."""

    base: str                  # shipped set it starts from (x = 0: that set)
    shaped: bool               # the tuning references through the matched input shaper
    current_targets: bool      # compare.evaluate_targets("paper-simulation") (else SEARCH_TARGETS)
    cases: tuple
    random_samples: int
    iterations: int


#: name of the set a search found -> the search (``--for``); the defaults reproduce the set
SEARCHES = {
    # the 2 s window, no floors, no max tracking error: SEARCH_TARGETS
    "robust-simulation": Search("paper-simulation", False, False, CASES, 250, 400),
    # the shaped reference, ftlm compare's current targets, both couplings at 1 and 2 ms
    "robust-shaped": Search("robust-simulation", True, True, SHAPED_CASES, 0, SHAPED_ITERATIONS),
}


class Evaluator:
    def __init__(self, references=TUNING_REFERENCES, cases=CASES, shaped: bool = False,
                 current_targets: bool = False, base: str = "paper-simulation"):
        from ..parameter_sets import PAPER_SIMULATION

        self.references = tuple((label, shaped_reference(ref) if shaped else ref, stop)
                                for label, ref, stop in references)
        self.cases, self.current_targets, self.base = cases, current_targets, base
        # PSF: the paper's gains on the same (shaped or not) reference, coupling and step
        self.psf = {(label, coupling, step): run_case(PAPER_SIMULATION, "psf", ref, stop, coupling, step)
                    for label, ref, stop in self.references for coupling, step in cases}
        self.runs = 0

    def case_cost(self, fts: list[dict], psfs: list[dict], step: float) -> float:
        if not self.current_targets:
            return case_cost(fts, psfs)
        from ftlm_analysis.metrics import resolution_floors

        from .compare import evaluate_targets

        floors = resolution_floors(step_size=step)
        per_ref = [evaluate_targets("paper-simulation", {"fixed_time": ft, "psf": psf}, floors=floors)
                   for ft, psf in zip(fts, psfs)]
        worst = 0.0
        for t, entry in enumerate(per_ref[0]):
            for j in range(2):
                if entry["kind"] == "margin>0":
                    worst = max(worst, max(margin_cost(entries[t]["values"][j], ft["k_b"][j])
                                           for entries, ft in zip(per_ref, fts)))
                else:
                    costs = [target_cost(entries[t], j) for entries in per_ref]
                    worst = max(worst, geometric_mean(costs))
        return worst

    def cost(self, x: dict, bound: float = math.inf) -> float:
        """J of candidate ``x``; stops early once the cost exceeds ``bound`` (cannot win)."""
        values = candidate_values(x, self.base)
        worst = 0.0
        # the most demanding case first: a candidate that fails there costs one short run
        for coupling, step in sorted(self.cases, key=lambda c: (c[0] != "jacobi", -c[1])):
            fts = []
            for label, ref, stop in self.references:
                self.runs += 1
                ft = run_case(values, "ft", ref, stop, coupling, step)
                if "failed_at" in ft:
                    return max(worst, failure_cost(ft, stop))
                fts.append(ft)
            worst = max(worst, self.case_cost(fts, [self.psf[(label, coupling, step)] for label, _, _ in self.references],
                                              step))
            if worst > bound:
                return worst
        return worst


def search(iterations: int, seed: int, random_samples: int = 0, say=print, found: str = "robust-simulation"
           ) -> tuple[dict, float]:
    """The search of ``SEARCHES[found]``: ``random_samples`` draws from ``BOX`` (the start
    included), then the (1+1)-ES from the best. Coordinates: beta, gamma as offsets from the
    start set's, multipliers in log (0: the start set)."""
    from ..parameter_sets import PARAMETER_SETS

    spec = SEARCHES[found]
    rng = np.random.default_rng(seed)
    ev = Evaluator(cases=spec.cases, shaped=spec.shaped, current_targets=spec.current_targets, base=spec.base)
    names = list(COMPOSITE) + list(MULTIPLIERS)
    start = PARAMETER_SETS[spec.base]
    origin = {n: (float(start.get(f"controller.{n}", 0.0)) if int(start.get("controller.variant", 0)) else 0.0)
              for n in COMPOSITE}
    to_x = lambda v: {n: (origin[n] + float(v[i]) if n in COMPOSITE else float(math.exp(v[i])))
                      for i, n in enumerate(names)}
    wall0 = time.monotonic()
    z = np.zeros(len(names))
    best = ev.cost(to_x(z))
    say(f"start ({spec.base}" + (", the law as written: variant 1 with beta = gamma = 0" if not any(origin.values())
                                 else "") + f"): J = {best:.4g}  ({ev.runs} runs, {time.monotonic() - wall0:.0f} s)")
    low = np.array([BOX[n][0] - origin[n] if n in COMPOSITE else math.log(BOX[n][0]) for n in names])
    high = np.array([BOX[n][1] - origin[n] if n in COMPOSITE else math.log(BOX[n][1]) for n in names])
    for i in range(1, random_samples + 1):
        trial = rng.uniform(low, high)
        j = ev.cost(to_x(trial), bound=best)
        if j < best:
            z, best = trial, j
            say(f"random {i:4d}: J = {best:.4g}  " + ", ".join(f"{n} {v:.4g}" for n, v in to_x(z).items())
                + f"  ({ev.runs} runs, {time.monotonic() - wall0:.0f} s)")
    step = 0.3
    for it in range(1, iterations + 1):
        trial = z + step * rng.standard_normal(len(names))
        j = ev.cost(to_x(trial), bound=best)
        if j < best:
            z, best = trial, j
            step *= 1.5
            say(f"{it:4d}: J = {best:.4g}  step {step:.3g}  " + ", ".join(f"{n} {v:.4g}" for n, v in to_x(z).items())
                + f"  ({ev.runs} runs, {time.monotonic() - wall0:.0f} s)")
        else:
            step *= 1.5 ** -0.25
        step = min(max(step, 0.03), 1.0)
    say(f"{iterations} steps, {ev.runs} runs, {time.monotonic() - wall0:.0f} s")
    return to_x(z), best


def score(values: dict, say=print) -> bool:
    """The paper's reference (through the set's shaper if it has one), 20 s, GS and Jacobi at 1
    and 2 ms: ftlm compare's paper-simulation targets (``compare.evaluate_targets``: every
    steady-state window, the resolution floors at the run's step) against PSF of
    paper-simulation on the same reference, coupling and step."""
    from ftlm_analysis.metrics import resolution_floors

    from .compare import evaluate_targets
    from ..parameter_sets import PAPER_SIMULATION

    reference = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("reference.")}
    ok_all = True
    for coupling, step in (("gauss-seidel", 1e-3), ("gauss-seidel", 2e-3), ("jacobi", 1e-3), ("jacobi", 2e-3)):
        ft = run_case(values, "ft", reference, 20.0, coupling, step)
        psf = run_case(PAPER_SIMULATION, "psf", reference, 20.0, coupling, step)
        if "failed_at" in ft:
            say(f"{coupling} {step * 1e3:g} ms: FAILED at t = {ft['failed_at']:.4g} s")
            ok_all = False
            continue
        parts, ok = [], True
        for t in evaluate_targets("paper-simulation", {"fixed_time": ft, "psf": psf},
                                  floors=resolution_floors(step_size=step)):
            ok &= all(t["holds"])
            shown = t.get("ratio", t["values"])
            parts.append(f"{t['metric']} {shown[0]:.3g} / {shown[1]:.3g}{'' if all(t['holds']) else ' (NO)'}")
        ok_all &= ok
        say(f"{coupling} {step * 1e3:g} ms: {'all targets hold' if ok else 'NOT all targets'}: " + "; ".join(parts))
    return ok_all


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ftlm.studies.robust_tuning")
    sub = parser.add_subparsers(dest="command", required=True)
    s = sub.add_parser("search", help="the search on the tuning references")
    s.add_argument("--for", dest="found", choices=list(SEARCHES), default="robust-simulation",
                   help="the set the search is for (its start, references, targets and cases: SEARCHES)")
    s.add_argument("--iterations", type=int, default=None, help="ES steps (default: the search's)")
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--random", type=int, default=None,
                   help="random draws from BOX before the ES (default: the search's)")
    c = sub.add_parser("score", help="a shipped set on the paper's reference")
    c.add_argument("--set", default="robust-simulation")
    args = parser.parse_args(argv)
    if args.command == "search":
        spec = SEARCHES[args.found]
        iterations = spec.iterations if args.iterations is None else args.iterations
        random_samples = spec.random_samples if args.random is None else args.random
        x, j = search(iterations, args.seed, random_samples, found=args.found)
        print(f"best J = {j:.4g}: " + ", ".join(f"{n} = {v:.4g}" for n, v in x.items()))
        return 0
    from ..parameter_sets import PARAMETER_SETS

    return 0 if score(dict(PARAMETER_SETS[args.set])) else 1


if __name__ == "__main__":
    raise SystemExit(main())
