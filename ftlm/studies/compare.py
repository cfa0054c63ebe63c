"""``ftlm compare``, the main job: the controllers on the same plant, side by side.

Builds the SSPs if they are missing or older than our sources, and runs through our master,
per scenario (``SCENARIOS``), each of its runs (``Scenario.runs``: an SSP, a parameter set,
maybe overrides). The run names say what each is:

* ``psf``: ``FTLM_PSF.ssp``, the paper's PSF (eq. 73) with the paper's gains;
* ``fixed_time_as_written``: ``FTLM.ssp``, the paper's law as written with the paper's gains;
* ``fixed_time``: ``FTLM.ssp`` with a tuned set: the fixed-time law plus deflection-rate
  feedback (the composite output of ftlm_controller.variants, retuned);
* ``psf_feedback``: ``FTLM_PSF.ssp`` with the same tuned set: PSF (the paper's gains) plus
  the same deflection feedback (the same beta, gamma);
* shaped scenarios: ``psf`` on the reference shaped for PSF's own linearised closed loop
  (``*-psf-loop`` sets), ``fixed_time_as_written`` on the one shaped for the clamped-hub modes
  (the loop of a law that holds the hubs to the reference), and the named variants
  ``psf_clamped_hub_shaper`` / ``fixed_time_as_written_psf_loop_shaper`` on the other shaper;
  the first comparison gives each controller its own loop's shaper, the others the same shaper
  to both;
* scenario ``default`` (``ftlm compare`` with no ``--scenario``): ``fixed_time_default`` and
  ``psf`` are FTLM.ssp and FTLM_PSF.ssp with no parameter set (their default binding, the
  FMUs' start values: what every importer runs), beside ``psf_own_loop_shaper`` (PSF on the
  shaper of its own loop) and ``fixed_time_as_written`` (the paper's law as written on the same
  shaped reference);
* scenario ``robust-shaped``: ``fixed_time`` is ``robust-shaped`` (the composite-output set tuned to
  survive Jacobi coupling, on the clamped-hub shaper).

Each scenario's ``comparisons`` pit a run against a baseline run. Every comparison scores the
same rows: the paper's claims (ftlm_analysis.claims.PAPER_CLAIMS: Sec. 4.2 max tracking error
and max vibration, Table 2 peak-to-peak and steady-state tracking error, steady-state vibration
and its peak-to-peak, peak torque <= 1.25 x, the hub error inside k_b), then ``COMMON_EXTRA``,
then the comparison's own list (``TARGETS``: what a tuned set was tuned to meet); a scenario
adds rows, never drops one. Metrics (ftlm_analysis.metrics) use the plant's true state
(``plant.*_true``); the controllers were fed the measured outputs. Each row is a win, a tie
(within the metric's resolution floor, metrics.resolution_floors: the rig's encoder and strain
gauge; the same figures in simulation) or a loss per joint, a bound is met or missed; the
headline counts them, ties as ties. Steady-state rows are evaluated for every window of
metrics.WINDOWS_S. Every run's tracking is also scored against the command the user gave
(the unshaped reference, ``against_command``). Writes into the output folder:

* ``<run>.csv``: every connector, fmpy's CSV format;
* ``fig3_tracking.png`` ... ``fig6_control_input.png``: the paper's Figs. 3-6;
* ``metrics.json``: ``{"ftlm_version", "scenario", "controllers": {run: metrics}, "comparisons": [...],
  "targets": [...], "all_targets_hold"}`` (a comparison: ``targets``, every row evaluated;
  ``summary`` and ``paper_claims``, one verdict per claim and joint; ``counts``, ``headline``);
  fixed-time entries also carry
  ``barrier_margin_law_min_rad`` = min over the run of k_b - |f1| with the law's own f1
  (``controller.f1_i``: the composite error for the variant, the hub error as written);
  every entry has ``against_command``: the tracking metrics against the unshaped command (the
  cost of a shaper's delay; the same as the entry's own without a shaper) and ``shaper_delay_s``;
  ``targets`` is the first comparison's rows;
* ``metrics.md``: the same as tables (the paper's Table 2 layout first), beside the
  paper's numbers, and one claims table per comparison.

Each CSV is complete on disk before the next run starts, so a failure in a later run keeps
the earlier ones.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftlm_io.errors import FtlmError
from ftlm_io.atomic import check_folder, locked, write_text
from ftlm_io.version import generation_tool, version

from .. import paper
from ftlm_analysis.claims import MET, PAPER_CLAIMS, as_claims, count, evaluate, headline, summarise
from ftlm_analysis.figures import write_figures
from ftlm_analysis.metrics import KEYS, WIN, WINDOWS_S, resolution_floors, run_metrics, unit_of, window_key


@dataclass(frozen=True)
class Run:
    """One simulation of a scenario: ``ssp`` in the build folder, a parameter set, overrides."""

    ssp: str
    parameter_set: str | None   # None: the SSP's default binding (the FMUs' start values)
    label: str
    overrides: tuple = ()      # ((component.variable, value), ...) on top of the set


@dataclass(frozen=True)
class Comparison:
    controller: str            # run name
    baseline: str              # run name
    targets: str | None = None   # key of TARGETS: rows added to the paper's claims


@dataclass(frozen=True)
class Scenario:
    title: str
    folder: str                # default output folder under results/
    claims: dict               # the paper's numbers (ftlm.paper)
    runs: dict                 # run name -> Run
    comparisons: tuple
    stop_time: float | None = None   # None: the SSP's (20 s)
    note: str = ""


def _degrees(value: float) -> float:
    return value * math.pi / 180.0


# A reference no set was tuned on (generalisation): other amplitudes (one larger, one
# smaller than the tuning reference's 15 / 10 deg) and another period (12 s instead of 10 s),
# fixed before any run on it; two periods.
GENERALISATION_REFERENCE = (("reference.amplitude_1", _degrees(20.0)), ("reference.amplitude_2", _degrees(5.0)),
                            ("reference.period_1", 12.0), ("reference.period_2", 12.0))
GENERALISATION_STOP_S = 24.0


_FEEDBACK = ("controller.variant", "controller.beta_1", "controller.beta_2", "controller.gamma_1",
             "controller.gamma_2")


def _tuned_controller(tuned_set: str, feedback_only: bool = False) -> tuple:
    """A tuned set's controller values that differ from the paper's set it was tuned from, as
    overrides (to put its controller on another plant); ``feedback_only``: only the deflection
    feedback (variant, beta, gamma: what PSF takes of it)."""
    from ..parameter_sets import PARAMETER_SETS, TUNED_FROM

    tuned, paper = PARAMETER_SETS[tuned_set], PARAMETER_SETS[TUNED_FROM[tuned_set]]
    return tuple((k, v) for k, v in tuned.items()
                 if k.startswith("controller.") and v != paper.get(k) and (not feedback_only or k in _FEEDBACK))


def _variant_runs(paper_set: str, tuned_set: str, overrides: tuple = (), tuned_on: str | None = None) -> dict:
    """psf, fixed_time_as_written, fixed_time (tuned) and psf_feedback (PSF + the tuned set's
    feedback) on the plant of ``paper_set``; ``tuned_on``: put the tuned controller on it."""
    on = tuned_on or tuned_set
    ft = _tuned_controller(tuned_set) if tuned_on else ()
    psf = _tuned_controller(tuned_set, feedback_only=True) if tuned_on else ()
    return {
        "psf": Run("FTLM_PSF.ssp", paper_set, "PSF (paper's gains)", overrides),
        "fixed_time_as_written": Run("FTLM.ssp", paper_set, "fixed-time as written (paper's gains)", overrides),
        "fixed_time": Run("FTLM.ssp", on, f"fixed-time + deflection feedback ({tuned_set})", ft + overrides),
        "psf_feedback": Run("FTLM_PSF.ssp", on, f"PSF (paper's gains) + the same deflection feedback ({tuned_set})",
                            psf + overrides),
    }


def _variant_comparisons(targets: str) -> tuple:
    return (Comparison("fixed_time", "psf", targets),
            Comparison("fixed_time", "psf_feedback", targets),
            Comparison("fixed_time_as_written", "psf", targets))


def _shaped_runs(clamped_hub_set: str, psf_loop_set: str) -> dict:
    """Both controllers on references shaped two ways: for the clamped-hub modes (the loop of a
    law that holds the hubs to the reference: the fixed-time law's) and for PSF's own linearised
    closed loop (parameter_sets.psf_loop_shaper). ``psf`` and ``fixed_time_as_written`` get
    the shaper of their own loop; the other two runs are the named variants on the other shaper."""
    return {"psf": Run("FTLM_PSF.ssp", psf_loop_set, "PSF (paper's gains), shaper for PSF's own loop"),
            "fixed_time_as_written": Run("FTLM.ssp", clamped_hub_set,
                                         "fixed-time as written (paper's gains), clamped-hub shaper (its own loop)"),
            "psf_clamped_hub_shaper": Run("FTLM_PSF.ssp", clamped_hub_set, "PSF (paper's gains), clamped-hub shaper"),
            "fixed_time_as_written_psf_loop_shaper": Run("FTLM.ssp", psf_loop_set,
                                                         "fixed-time as written (paper's gains), PSF-loop shaper")}


# each on the shaper of its own loop first (the headline), then both on the same shaper
_SHAPED_COMPARISONS = (Comparison("fixed_time_as_written", "psf"),
                       Comparison("fixed_time_as_written", "psf_clamped_hub_shaper"),
                       Comparison("fixed_time_as_written_psf_loop_shaper", "psf"))


# What every importer runs: FTLM.ssp and FTLM_PSF.ssp with no parameter set, i.e. the SSPs'
# default binding, the FMUs' own start values (the sampled fixed-time law, implicit with the
# computation delay, the paper's Section 4.1 gains; PSF with the paper's gains; the default plant;
# the reference shaped ZVD x ZV at the plant's clamped-hub modes). Beside it: PSF on the shaper of
# its own closed loop, and the paper's law as written (explicit, no delay) on the same reference.
_DEFAULT_RUNS = {
    "fixed_time_default": Run("FTLM.ssp", None, "fixed-time, the FMUs' start values (sampled law: implicit + "
                                                "computation delay, Sec. 4.1 gains; clamped-hub shaper)"),
    "psf": Run("FTLM_PSF.ssp", None, "PSF (paper's gains), the FMUs' start values (the same clamped-hub shaper)"),
    "psf_own_loop_shaper": Run("FTLM_PSF.ssp", "shaped-psf-loop", "PSF (paper's gains), shaper for PSF's own loop"),
    "fixed_time_as_written": Run("FTLM.ssp", "shaped", "fixed-time as written (paper's gains: explicit, no delay), "
                                                       "clamped-hub shaper"),
}

SCENARIOS: dict[str, Scenario] = {
    "default": Scenario(
        "what every importer gets (the FMUs' start values, no parameter set) against PSF on the same reference",
        "compare-default", paper.SIMULATION, _DEFAULT_RUNS,
        (Comparison("fixed_time_default", "psf", "paper-simulation"),
         Comparison("fixed_time_default", "psf_own_loop_shaper", "paper-simulation"),
         Comparison("fixed_time_as_written", "psf", "paper-simulation")),
        note="No parameter set: each SSP's default binding, the FMUs' start values, which is what fmpy's "
             "simulate_ssp, Ecos, CoFmuPy and libcosim run without one. The paper's simulation with its "
             "plain square reference: `ftlm compare --scenario paper-simulation`."),
    "paper-simulation": Scenario(
        "paper Section 4 simulation", "compare", paper.SIMULATION,
        _variant_runs("paper-simulation", "tuned-simulation"),
        _variant_comparisons("paper-simulation"),
        note="`tuned-simulation` was tuned on this very run: its scores here are not evidence; "
             "see scenario `generalisation`."),
    "generalisation": Scenario(
        "paper Section 4 simulation, a reference no set was tuned on (20 / 5 deg, 12 s period)",
        "compare-generalisation", paper.SIMULATION,
        _variant_runs("paper-simulation", "tuned-simulation", GENERALISATION_REFERENCE),
        _variant_comparisons("paper-simulation"), stop_time=GENERALISATION_STOP_S),
    "virtual-rig": Scenario(
        "paper Section 5 experiment on the virtual rig", "compare-virtual-rig", paper.EXPERIMENT,
        _variant_runs("virtual-rig", "tuned-virtual-rig"),
        _variant_comparisons("virtual-rig"),
        note="`tuned-virtual-rig` was tuned on this rig and reference (10 s runs): see scenario "
             "`virtual-rig-generalisation`."),
    "virtual-rig-generalisation": Scenario(
        "paper Section 5 experiment on the virtual rig, a reference no set was tuned on (20 / 5 deg, 12 s)",
        "compare-virtual-rig-generalisation", paper.EXPERIMENT,
        _variant_runs("virtual-rig", "tuned-virtual-rig", GENERALISATION_REFERENCE),
        _variant_comparisons("virtual-rig"), stop_time=GENERALISATION_STOP_S),
    "shaped": Scenario(
        "paper Section 4 simulation, both controllers on the input-shaped reference", "compare-shaped",
        paper.SIMULATION, _shaped_runs("shaped", "shaped-psf-loop"), _SHAPED_COMPARISONS),
    "virtual-rig-shaped": Scenario(
        "paper Section 5 experiment on the virtual rig, both controllers on the input-shaped reference",
        "compare-virtual-rig-shaped", paper.EXPERIMENT,
        _shaped_runs("virtual-rig-shaped", "virtual-rig-shaped-psf-loop"), _SHAPED_COMPARISONS),
    "robust-shaped": Scenario(
        "paper Section 4 simulation, the composite-output set tuned to survive every importer's coupling "
        "(robust-shaped) against PSF, both on the input-shaped reference", "compare-robust-shaped",
        paper.SIMULATION,
        {**_shaped_runs("shaped", "shaped-psf-loop"),
         "fixed_time": Run("FTLM.ssp", "robust-shaped",
                           "fixed-time + deflection feedback (robust-shaped), clamped-hub shaper")},
        (Comparison("fixed_time", "psf", "paper-simulation"),
         Comparison("fixed_time", "psf_clamped_hub_shaper", "paper-simulation"),
         Comparison("fixed_time_as_written", "psf", "paper-simulation"),
         Comparison("fixed_time_as_written", "psf_clamped_hub_shaper", "paper-simulation")),
        note="`robust-shaped` was tuned on other shaped references (ftlm/studies/robust_tuning.py), never on this one; "
             "under Jacobi coupling: `python -m ftlm.studies.robust_tuning score --set robust-shaped` (docs/ssp.md)."),
    "paper-decoupled": Scenario(
        "paper Section 4 simulation on a decoupled, light, stiff link 2 (h = 0, J2 = 0.0064, Ks2 = 6.9)",
        "compare-paper-decoupled", paper.SIMULATION,
        {**_variant_runs("paper-decoupled", "tuned-simulation", tuned_on="paper-decoupled"),
         "psf_shaped": Run("FTLM_PSF.ssp", "paper-decoupled-shaped-psf-loop",
                           "PSF (paper's gains), shaper for PSF's own loop"),
         "psf_shaped_clamped_hub": Run("FTLM_PSF.ssp", "paper-decoupled-shaped", "PSF (paper's gains), clamped-hub shaper"),
         "fixed_time_as_written_shaped": Run("FTLM.ssp", "paper-decoupled-shaped",
                                             "fixed-time as written (paper's gains), clamped-hub shaper (its own loop)")},
        (Comparison("fixed_time_as_written", "psf"),
         Comparison("fixed_time_as_written_shaped", "psf_shaped"),
         Comparison("fixed_time_as_written_shaped", "psf_shaped_clamped_hub"),
         Comparison("fixed_time", "psf"),
         Comparison("fixed_time", "psf_feedback")),
        note="`fixed_time` / `psf_feedback`: the `tuned-simulation` controllers on this plant "
             "(tuned on the paper-simulation plant, not this one)."),
}

# Rows a comparison adds to the paper's claims (ftlm_analysis.claims.PAPER_CLAIMS, scored for
# every comparison): list name -> [(description, metrics key, kind, bound)]. Kinds, for the
# controller C against the baseline B on each joint (d = the metric's resolution floor):
#   "lower":   C < B - d (a win; within d is a tie and does not hold);
#   "ratio<=": bound < 1 ("X % lower"): C / B <= bound and a win (C < B - d);
#              bound >= 1 ("no higher", "<= 1.3 x"): C / B <= bound, or a tie;
#   "margin>0": C's value > 0.
# A steady-state key (metrics.STEADY_STATE_BASES) is evaluated for every window of WINDOWS_S.
TARGETS = {
    # what the tuned sets were tuned to meet (docs/reproduction.md), and the search of
    # ftlm/studies/robust_tuning.py scores: the tuning targets, not the paper's claims
    "paper-simulation": (
        ("max tracking error lower", "tracking_error_max_deg", "lower", None),
        ("steady-state tracking error >= 60 % lower", "tracking_error_steady_state_deg", "ratio<=", 0.4),
        ("vibration RMS no higher", "vibration_rms_deg", "ratio<=", 1.0),
        ("vibration settling time no higher", "vibration_settling_time_s", "ratio<=", 1.0),
        ("peak torque <= 1.25 x", "torque_peak_Nm", "ratio<=", 1.25),
        ("abs(f1) < k_b at every step (the law's f1)", "barrier_margin_law_min_rad", "margin>0", 0.0),
        ("abs(theta - theta_d) < k_b at every step (hub error)", "barrier_margin_min_rad", "margin>0", 0.0),
    ),
    "virtual-rig": (
        ("max tracking error lower", "tracking_error_max_deg", "lower", None),
        ("steady-state tracking error >= 60 % lower", "tracking_error_steady_state_deg", "ratio<=", 0.4),
        ("steady-state vibration >= 30 % lower", "vibration_steady_state_deg", "ratio<=", 0.7),
    ),
    # the paper's claims themselves (the rows every comparison shows)
    "paper": PAPER_CLAIMS,
}
# rows every comparison adds after the paper's claims: vibration RMS and settling (the paper's
# "decay more rapidly", Sec. 4.2) and the law's own barrier (skipped where the run has no f1)
COMMON_EXTRA = (
    ("vibration RMS lower", "vibration_rms_deg", "lower", None, "Sec. 4.2 (decay)"),
    ("vibration settling time (0.1 deg) lower", "vibration_settling_time_s", "lower", None, "Sec. 4.2 (decay)"),
    ("abs(f1) < k_b at every step (the law's f1)", "barrier_margin_law_min_rad", "margin>0", 0.0, "Sec. 4.2"),
)


def comparison_rows(comparison: "Comparison") -> tuple:
    """The claims a comparison scores: the paper's, the common extra rows, then its own list
    (rows already present by description are not repeated)."""
    rows, seen = [], set()
    for row in (*PAPER_CLAIMS, *as_claims(COMMON_EXTRA),
                *(as_claims(TARGETS[comparison.targets]) if comparison.targets else ())):
        if row.text not in seen:
            seen.add(row.text)
            rows.append(row)
    return tuple(rows)


def add_arguments(parser) -> None:
    parser.add_argument("--scenario", choices=list(SCENARIOS), default="default",
                        help="default: 'default', the FMUs' start values (what every importer runs) against PSF; "
                             "'paper-simulation': the paper's Section 4 simulation (plain square reference)")
    parser.add_argument("--build-dir", type=Path, default=Path("build"),
                        help="where the FMUs and SSPs are (built there if missing or older than the sources)")
    parser.add_argument("--output-dir", type=Path, default=None,
                        help="default: results/<the scenario's folder>: results/compare-default (default), "
                             "results/compare (paper-simulation)")
    parser.add_argument("--stop-time", type=float, default=None, help="default: the scenario's (20 s for most)")
    parser.add_argument("--step-size", type=float, default=None, help="default: the SSP's (1 ms)")
    parser.add_argument("--quiet", action="store_true")


def run(args) -> int:
    scenario = SCENARIOS[args.scenario]
    out_dir = check_folder(args.output_dir or Path("results") / scenario.folder, [args.build_dir],
                           "comparison results")
    with locked(out_dir, "comparison results folder", folder=True):   # a second compare there fails at once
        return _run(args, out_dir, scenario)


def _run(args, out_dir, scenario) -> int:
    from ftlm.build import build_all
    from ftlm_cosim.master import simulate

    ssp_files = sorted({r.ssp for r in scenario.runs.values()})
    stale = build_is_stale(args.build_dir, ssp_files)
    if stale:
        _say(args, f"building FMUs and SSPs into {args.build_dir} ({stale})")
        build_all(args.build_dir)
    stop_time = args.stop_time if args.stop_time is not None else scenario.stop_time

    runs, metrics, k_b_of, deadzone_of = {}, {}, {}, {}
    failed = {}   # run name -> why it stopped: a result of the scenario, the others are still scored
    result = None
    for name, spec in scenario.runs.items():
        ssp_path = args.build_dir / spec.ssp
        values = run_values(spec)
        _say(args, f"running {ssp_path} ({name}: {spec.label}; parameter set {_set_name(spec)}"
                   + (f" + {len(spec.overrides)} overrides" if spec.overrides else "") + ")")
        try:
            result = simulate(ssp_path, stop_time=stop_time, step_size=args.step_size,
                              parameter_set=spec.parameter_set, overrides=dict(spec.overrides),
                              output=out_dir / f"{name}.csv", progress=not args.quiet,
                              force=getattr(args, "force", False))
        except FtlmError as stopped:   # e.g. the law as written reaching its barrier at 2 ms
            failed[name] = str(stopped)
            _say(args, f"{name} did not complete, not scored: {stopped}")
            continue
        _say(args, str(result))
        values.update(result.parameters)   # what the master applied, where it reports it
        k_b_of[name] = [float(values["controller.k_b_1"]), float(values["controller.k_b_2"])]
        deadzone_of[name] = [(float(values.get(f"plant.b_l{j}", 0.0)), float(values.get(f"plant.b_r{j}", 0.0)))
                             for j in (1, 2)]
        k_b = [float(values["controller.k_b_1"]), float(values["controller.k_b_2"])]
        runs[name] = load_run(result.output)
        metrics[name] = run_metrics(**_metric_inputs(runs[name]), k_b=k_b)
        if runs[name].get("law_f1") is not None:
            law_f1 = runs[name]["law_f1"]
            metrics[name]["barrier_margin_law_min_rad"] = [
                float(np.min(k_b[j] - np.abs(law_f1[j]))) for j in range(2)]
        metrics[name].update(against_command(values, runs[name], k_b))
        metrics[name]["parameter_set"] = _set_name(spec)
        metrics[name]["overrides"] = {k: v for k, v in spec.overrides}
        metrics[name]["label"] = spec.label

    if result is None:
        raise FtlmError(f"compare {args.scenario}: no run completed: "
                        + "; ".join(f"{name}: {why}" for name, why in failed.items()))
    if failed:   # score what completed: the runs and comparisons of the failed ones are named, not dropped
        scenario = dataclasses.replace(
            scenario, runs={n: r for n, r in scenario.runs.items() if n not in failed},
            comparisons=tuple(c for c in scenario.comparisons if c.controller not in failed
                              and c.baseline not in failed))
    step = args.step_size if args.step_size is not None else result.step_size
    floors = resolution_floors(step_size=step)
    comparisons = [score_comparison(c, metrics, floors) for c in scenario.comparisons]
    document = {"ftlm_version": version(), "scenario": args.scenario, "title": scenario.title, "floors": floors,
                "windows_s": list(WINDOWS_S), "controllers": metrics, "comparisons": comparisons,
                "failed_runs": failed,
                "targets": comparisons[0]["targets"] if comparisons else [],
                "all_targets_hold": comparisons[0]["all_hold"] if comparisons else False}
    write_text(out_dir / "metrics.json", json.dumps(_json_values(document), indent=2, allow_nan=False) + "\n")
    write_text(out_dir / "metrics.md", metrics_table(args.scenario, scenario, metrics, floors)
               + "\n" + "\n".join(targets_table(c, scenario) for c in comparisons)
               + f"\nWritten by {generation_tool()}.\n")
    figures = write_figures(runs, out_dir, f" ({args.scenario})",
                            labels={name: spec.label for name, spec in scenario.runs.items()},
                            k_b=k_b_of, deadzone=deadzone_of,
                            sets={name: _set_name(spec) for name, spec in scenario.runs.items()})
    _say(args, f"wrote {out_dir / 'metrics.json'}, {out_dir / 'metrics.md'} and {len(figures)} figures")
    for c in comparisons:
        _say(args, f"paper's claims, {c['controller']} vs {c['baseline']}: {c['headline']}")
        lost = [f"{r['target']} ({' / '.join(r['verdict'])})" for r in c["summary"] if r["verdict"] != [WIN, WIN]
                and r["verdict"] != [MET, MET]]
        if lost:
            _say(args, "  not won on both joints: " + "; ".join(lost))
    if failed:
        raise FtlmError(f"compare {args.scenario}: " + "; ".join(f"{name} did not complete ({why})"
                                                               for name, why in failed.items())
                        + f"; the other runs are scored in {out_dir / 'metrics.md'}")
    return 0


def _json_values(value):
    """The document with NaN as null (JSON has no NaN): a metric with nothing to measure, e.g. a
    steady state in a run too short to have one."""
    if isinstance(value, dict):
        return {k: _json_values(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_values(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def score_comparison(c: Comparison, metrics: dict, floors: dict) -> dict:
    """One comparison of a scenario: every row of :func:`comparison_rows` evaluated
    (ftlm_analysis.claims), the per-claim summary (windows folded) and its counts."""
    targets = evaluate(comparison_rows(c), metrics, c.controller, c.baseline, floors)
    paper_texts = {claim.text for claim in PAPER_CLAIMS}
    summary = summarise(targets)
    paper_rows = [r for r in summary if r["target"] in paper_texts]
    return {"controller": c.controller, "baseline": c.baseline, "targets_list": c.targets,
            "targets": targets, "summary": summary, "paper_claims": paper_rows,
            "counts": count(paper_rows), "headline": headline(paper_rows),
            "all_hold": all(all(t["holds"]) for t in targets)}


def against_command(values: dict, run: dict, k_b) -> dict:
    """``against_command``: the tracking metrics of a run against the command the user gave
    (the reference with its shapers off; the reference itself when it is not shaped), the time
    to come within 0.5 deg after each edge of that command (``tracking_settling_time_s``, the
    worst edge) and ``shaper_delay_s`` (0 without a shaper)."""
    command = unshaped_command(values, run["time"])
    if command is None:
        theta_cmd, dtheta_cmd, delays = run["theta_ref"], run["dtheta_ref"], (0.0, 0.0)
    else:
        theta_cmd, dtheta_cmd, delays = command
    against = run_metrics(run["time"], run["theta"], theta_cmd, dtheta_cmd, run["alpha"], run["tau"], k_b=k_b)
    return {"against_command": {k: v for k, v in against.items() if k.startswith("tracking_")},
            "shaper_delay_s": [float(d) for d in delays]}


def run_values(spec: Run) -> dict:
    """The parameter values of a run as far as our sets know them: the set, then the overrides
    (no set: only the overrides; the master reports the default binding it applied)."""
    from ..parameter_sets import PARAMETER_SETS

    if spec.parameter_set is not None:
        return {**PARAMETER_SETS[spec.parameter_set], **dict(spec.overrides)}
    # no set: the master reports what it applied (the default binding); the barrier k_b is the
    # fixed-time controller's start value, which also scores a PSF run's hub error (PSF has none)
    from ftlm_controller.gains import FixedTimeGains

    gains = FixedTimeGains()
    return {"controller.k_b_1": gains.k_b_1, "controller.k_b_2": gains.k_b_2, **dict(spec.overrides)}


def _set_name(spec: Run) -> str:
    """The set a run selects, or the SSP's default binding (the FMUs' start values) when none."""
    from ..systems import DEFAULT_SET

    return spec.parameter_set if spec.parameter_set is not None else DEFAULT_SET


def unshaped_command(values: dict, time: np.ndarray):
    """(theta_cmd (2, n), dtheta_cmd (2, n), shaper delays) of the run's reference with its
    shapers off: the command the shaper delays; None if the reference is not shaped."""
    from ftlm_controller.reference import ReferenceGenerator, ReferenceParams

    reference = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("reference.")}
    shaped = ReferenceGenerator(ReferenceParams.from_dict(reference))
    if all(s is None for s in shaped.shapers):
        return None
    plain = {**reference, **{f"mode{m}_shaper_{j}": 0 for m in (1, 2) for j in (1, 2)}}
    generator = ReferenceGenerator(ReferenceParams.from_dict(plain))
    rows = [generator.evaluate_scalars(t) for t in time]
    theta = np.array([[p[j] for p, _, _ in rows] for j in range(2)])
    dtheta = np.array([[v[j] for _, v, _ in rows] for j in range(2)])
    return theta, dtheta, shaped.shaper_durations


def build_is_stale(build_dir: Path, ssp_files) -> str:
    """Why the SSPs in ``build_dir`` must be (re)built ("" if they are current): missing, or
    older than a source file of our packages (so a run never uses a parameter set or an FMU
    interface of an older checkout)."""
    paths = [Path(build_dir) / f for f in ssp_files]
    missing = [p.name for p in paths if not p.is_file()]
    if missing:
        return "missing " + ", ".join(missing)
    oldest = min(p.stat().st_mtime for p in paths)
    root = Path(__file__).resolve().parent.parent
    for package in ("ftlm", "fmu_src", "ftlm_controller", "ftlm_plant", "ftlm_native", "ssp"):
        for source in (root / package).rglob("*"):
            if source.suffix in (".py", ".c", ".h", ".xml") and source.stat().st_mtime > oldest:
                return f"older than {source.relative_to(root)}"
    return ""


def load_run(csv_path: Path) -> dict[str, np.ndarray]:
    """The signals the metrics and figures need, from one result CSV."""
    from fmpy.util import read_csv

    data = read_csv(str(csv_path))

    def pair(component, template):
        return np.vstack([data[f"{component}.{template.format(j)}"] for j in (1, 2)])

    names = data.dtype.names
    return {
        "time": np.asarray(data["time"]),
        "theta": pair("plant", "theta{}_true"),
        "alpha": pair("plant", "alpha{}_true"),
        "law_f1": pair("controller", "f1_{}") if "controller.f1_1" in names
        and "controller.lambda1_1" in names else None,   # the fixed-time law's diagnostics
        "theta_ref": pair("reference", "theta{}_ref"),
        "dtheta_ref": pair("reference", "dtheta{}_ref"),
        "tau": pair("controller", "tau{}"),
    }


def _metric_inputs(run):
    return {key: run[key] for key in ("time", "theta", "theta_ref", "dtheta_ref", "alpha", "tau")}


TABLE2 = (  # (column, metrics key): the paper's Table 2 columns, and max vibration (Section 4.2)
    ("tracking error peak-to-peak", "tracking_error_peak_to_peak_deg"),
    ("tracking error max", "tracking_error_max_deg"),
    ("tracking error steady state (2 s)", "tracking_error_steady_state_deg"),
    ("vibration max", "vibration_max_deg"),
    ("vibration peak-to-peak in steady state (2 s)", "vibration_steady_state_peak_to_peak_deg"),
    ("vibration steady state (2 s)", "vibration_steady_state_deg"),
    ("vibration peak-to-peak over the run", "vibration_peak_to_peak_deg"),
)


def metrics_table(scenario_name: str, scenario: Scenario, metrics: dict, floors: dict) -> str:
    """Markdown: the paper's Table 2 layout (ours and the paper's), then every metric."""
    names = list(metrics)
    lines = [
        f"# Comparison: {scenario_name} ({scenario.title})",
        "",
        "Definitions: `ftlm_analysis/metrics.py`; metrics on the plant's true state. Values link 1 / link 2.",
        f"Steady state: the last W s before each reference transition and before the end, W = "
        f"{', '.join(f'{w:g}' for w in WINDOWS_S)} s (Table 2 columns: 2 s); a steady-state target holds "
        "only if it holds for every W.",
        "Resolution floors (a difference within them is a tie): tracking "
        f"{floors['tracking_deg'][0]:.2g} / {floors['tracking_deg'][1]:.2g} deg (encoder), vibration "
        f"{floors['vibration_deg'][0]:g} / {floors['vibration_deg'][1]:g} deg (strain-gauge noise), "
        f"times {floors['time_s'][0]:g} s (one step).",
        "Paper numbers: Section 4.2 text (simulation) or Table 2 (experiment); '-' where it gives none.",
        "",
        "Runs:",
        "",
    ]
    spec_of = scenario.runs
    for name in names:
        over = f", overrides {json.dumps(metrics[name]['overrides'])}" if metrics[name].get("overrides") else ""
        lines.append(f"* `{name}`: {spec_of[name].label}; `{spec_of[name].ssp}`, parameter set "
                     f"`{metrics[name]['parameter_set']}`{over}")
    if scenario.note:
        lines += ["", scenario.note]
    lines += ["", "Values in deg.", "", "| method | " + " | ".join(column for column, _ in TABLE2) + " |",
              "|---|" + "---|" * len(TABLE2)]
    for name in names:
        lines.append(f"| {name} (ours) | " + " | ".join(
            f"{_fmt(metrics[name][key][0])} / {_fmt(metrics[name][key][1])}" for _, key in TABLE2) + " |")
    for name, label in (("psf", "PSF"), ("fixed_time", "fixed-time")):
        lines.append(f"| {label} (paper) | " + " | ".join(
            _pair_claim(scenario.claims, name, key) for _, key in TABLE2) + " |")
    lines += ["", "## Tracking against the command the user gave (the unshaped reference)", "",
              "The errors above are against the reference the controllers were fed; a shaped reference "
              "lags the command by the shaper's delay, so here the same runs against the command itself "
              "(identical where the reference is not shaped). Within 0.5 deg: the time after each edge of "
              "the command until |theta - theta_cmd| stays within 0.5 deg, the worst edge.", "",
              "| run | shaper delay [s] | max error [deg] | ss 1 s [deg] | ss 2 s [deg] | ss 3 s [deg] | ss 4 s [deg] "
              "| within 0.5 deg after each edge [s] |",
              "|---|---|---|---|---|---|---|---|"]
    for n in names:
        a = metrics[n]["against_command"]
        cells = [metrics[n]["shaper_delay_s"], a["tracking_error_max_deg"]] + [
            a[window_key("tracking_error_steady_state_deg", w)] for w in WINDOWS_S] + [a["tracking_settling_time_s"]]
        lines.append(f"| {n} | " + " | ".join(f"{_fmt(c[0])} / {_fmt(c[1])}" for c in cells) + " |")
    lines.append(f"| fixed-time (paper) | 0 / 0 | {_pair_claim(scenario.claims, 'fixed_time', 'tracking_error_max_deg')} "
                 f"| | {_pair_claim(scenario.claims, 'fixed_time', 'tracking_error_steady_state_deg')} | | | |")
    lines += [
        "",
        "## All metrics",
        "",
        "| metric | unit | joint | " + " | ".join(f"{n}" for n in names) + " | FT (paper) | PSF (paper) |",
        "|---|---|---|" + "---|" * (len(names) + 2),
    ]
    for key in KEYS + ("barrier_margin_law_min_rad",):
        for joint in range(2):
            row = [metrics[n].get(key, [None, None])[joint] for n in names]
            lines.append(
                f"| {key} | {unit_of(key)} | {joint + 1} | " + " | ".join(_fmt(v) for v in row) + " | "
                f"{_fmt(_claim(scenario.claims, 'fixed_time', key, joint))} | "
                f"{_fmt(_claim(scenario.claims, 'psf', key, joint))} |")
    return "\n".join(lines) + "\n"


def evaluate_targets(targets: str, metrics: dict, controller: str = "fixed_time", baseline: str = "psf",
                     floors: dict | None = None) -> list[dict]:
    """The rows of list ``targets`` (TARGETS) for ``controller`` against ``baseline``:
    ftlm_analysis.claims.evaluate (values, ratio, floor, outcome, verdict, holds per joint, one
    entry per window for a steady-state key). ``floors``: metrics.resolution_floors() by default."""
    return evaluate(TARGETS[targets], metrics, controller, baseline, floors)


def targets_table(comparison: dict, scenario: Scenario) -> str:
    """Markdown: the comparison's headline, one summary row per claim (windows folded), then
    every row with its values, floor and verdict per joint."""
    c, b = comparison["controller"], comparison["baseline"]
    pair = lambda values: " / ".join(_fmt(v) for v in values)
    lines = [f"## Claims: `{c}` against `{b}`", "",
             f"`{c}`: {scenario.runs[c].label}; `{b}`: {scenario.runs[b].label}.", "",
             f"The paper's claims (ftlm_analysis/claims.py): **{comparison['headline']}**. A tie: the "
             "difference is within the resolution floor, neither reproduced nor refuted.", "",
             "| claim | source | verdict (link 1 / link 2) |", "|---|---|---|"]
    for row in comparison["summary"]:
        lines.append(f"| {row['target']} | {row['source']} | {' / '.join(row['verdict'])} |")
    lines += ["", "| claim | window | ours | theirs | ratio | floor | verdict |",
              "|---|---|---|---|---|---|---|"]
    for t in comparison["targets"]:
        window = f"{t['window_s']:g} s" if t.get("window_s") else ""
        unit = unit_of(t["metric"])
        if t["kind"] == "margin>0":
            lines.append(f"| {t['target']} | {window} | {pair(t['values'])} [{unit}] | | | | "
                         f"{' / '.join(t['verdict'])} |")
            continue
        bound = f" (bound {t['bound']:g} x)" if t["kind"] == "ratio<=" else ""
        lines.append(f"| {t['target']}{bound} | {window} | {pair(t['values'])} [{unit}] | "
                     f"{pair(t['baseline_values'])} [{unit}] | {pair(t['ratio'])} | {pair(t['floor'])} [{unit}] | "
                     f"{' / '.join(t['verdict'])} |")
    return "\n".join(lines) + "\n"


def _pair_claim(claims, controller, key):
    values = claims.get(controller, {}).get(key)
    return "-" if values is None else f"{_fmt(values[0])} / {_fmt(values[1])}"


def _claim(claims, controller, key, joint):
    values = claims.get(controller, {}).get(key)
    return None if values is None else values[joint]


def _fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a"
    if isinstance(value, float) and abs(value) >= 1e299:
        return "inf"
    return f"{value:.4g}"


def _say(args, text: str) -> None:
    if not args.quiet:
        print(f"ftlm compare: {text}", flush=True)
