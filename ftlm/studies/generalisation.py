"""Generalisation out of the tuning family: every shipped set and its PSF on references none of
the sets was tuned on, under both couplings at 1 and 2 ms, scored on the paper's claims.

    .venv/bin/python -m ftlm.studies.generalisation run      # the runs -> docs/generated/generalisation.json
    .venv/bin/python -m ftlm.studies.doc_sections            # every generated doc section from it

The tuned sets were tuned on square waves of 10-20 / 6-16 deg with 8-12 s periods
(robust_tuning.TUNING_REFERENCES, and the paper's 15 / 10 deg, 10 s). ``REFERENCES`` leave that
family: a 30 / 12 deg step, a 20 / 10 deg sine of 4 s period, a 40 / 25 deg square of 12 s
period (amplitudes above the range; a sine and a step are other waveforms). Each set's own
reference shaper (if it has one) shapes them, as it would any reference. Per set, reference and
case (``CASES``: Gauss-Seidel and Jacobi at 1 and 2 ms, in process, ftlm_analysis.closed_loop,
whose loops give the master's floats): the set's fixed-time controller and the set's PSF (its K1,
K2; same plant, same reference), scored by ftlm_analysis.claims on the rows every ``ftlm
compare`` comparison scores. A run that fails (the barrier guard, a non-finite state) is
reported with the time it failed at.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ftlm_batch.workers import cap_workers
from ftlm_io.atomic import write_text

DEG = math.pi / 180.0
ROOT = Path(__file__).resolve().parents[2]
RECORD = ROOT / "docs" / "generated" / "generalisation.json"

# name -> (reference.* values over the set's, run length [s])
REFERENCES = {
    "step 30 / 12 deg": ({"waveform_1": 1, "waveform_2": 1, "amplitude_1": 30 * DEG, "amplitude_2": 12 * DEG}, 8.0),
    "sine 20 / 10 deg, 4 s": ({"waveform_1": 2, "waveform_2": 2, "amplitude_1": 20 * DEG, "amplitude_2": 10 * DEG,
                               "period_1": 4.0, "period_2": 4.0}, 8.0),
    "square 40 / 25 deg, 12 s": ({"amplitude_1": 40 * DEG, "amplitude_2": 25 * DEG, "period_1": 12.0,
                                  "period_2": 12.0}, 12.0),
}
CASES = (("gauss-seidel", 1e-3), ("gauss-seidel", 2e-3), ("jacobi", 1e-3), ("jacobi", 2e-3))


def shipped_sets() -> list[str]:
    """Every set an SSP ships (ftlm.systems), in the order FTLM_PSF.ssp lists them."""
    from ..systems import SYSTEMS

    names: list[str] = []
    for system in SYSTEMS.values():
        names += [n for n in system.parameter_sets if n not in names]
    return names


def _metric_keys() -> list[str]:
    from ftlm_analysis.metrics import STEADY_STATE_BASES, WINDOWS_S, window_key

    from .compare import Comparison, comparison_rows

    keys = []
    for row in comparison_rows(Comparison("fixed_time", "psf")):
        keys += [window_key(row.key, w) for w in WINDOWS_S] if row.key in STEADY_STATE_BASES else [row.key]
    return keys


def run_cell(set_name: str, reference_name: str, coupling: str, step: float) -> dict:
    """Both runs of one cell: ``{"fixed_time": metrics or {"failed_at"}, "psf": ...}`` with only
    the metrics the claims read (NaN as None, for JSON)."""
    from ..parameter_sets import PARAMETER_SETS
    from .robust_tuning import run_case

    values = PARAMETER_SETS[set_name]
    changes, stop = REFERENCES[reference_name]
    reference = {**{k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("reference.")}, **changes}
    keys = _metric_keys()
    out = {}
    for run, controller in (("fixed_time", "ft"), ("psf", "psf")):
        m = run_case(values, controller, reference, stop, coupling, step)
        if "failed_at" in m:
            out[run] = {"failed_at": float(m["failed_at"])}
        else:
            out[run] = {k: [None if not math.isfinite(v) else v for v in m[k]] for k in keys if k in m}
    return out


def _task(args):
    return args, run_cell(*args)


def run_all(sets=None, workers: int = 2) -> dict:
    """Every cell; ``{"references", "cases", "sets", "cells": {set: {reference: {case: cell}}}}``."""
    sets = list(sets or shipped_sets())
    tasks = [(s, r, c, h) for s in sets for r in REFERENCES for c, h in CASES]
    workers = cap_workers(workers)   # more processes than cores only share them
    if workers > 1:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            results = pool.map(_task, tasks, chunksize=1)
    else:
        results = [_task(t) for t in tasks]
    cells: dict = {}
    for (s, r, c, h), cell in results:
        cells.setdefault(s, {}).setdefault(r, {})[case_name(c, h)] = cell
    return {"references": {n: {"reference": ref, "stop_s": stop} for n, (ref, stop) in REFERENCES.items()},
            "cases": [case_name(c, h) for c, h in CASES], "sets": sets, "cells": cells}


def case_name(coupling: str, step: float) -> str:
    return f"{'GS' if coupling == 'gauss-seidel' else 'Jacobi'} {step * 1e3:g} ms"


def _as_metrics(run: dict) -> dict:
    return {k: [math.nan if v is None else v for v in vs] for k, vs in run.items()}


def score_cell(cell: dict, step: float) -> dict:
    """The cell's claim summary (ftlm_analysis.claims) or the failure."""
    from ftlm_analysis.claims import count, evaluate, summarise
    from ftlm_analysis.metrics import resolution_floors

    from .compare import Comparison, comparison_rows

    failed = {run: cell[run]["failed_at"] for run in ("fixed_time", "psf") if "failed_at" in cell[run]}
    if failed:
        return {"failed": failed}
    metrics = {run: _as_metrics(cell[run]) for run in ("fixed_time", "psf")}
    entries = evaluate(comparison_rows(Comparison("fixed_time", "psf")), metrics, "fixed_time", "psf",
                       resolution_floors(step_size=step))
    summary = summarise(entries)
    from ftlm_analysis.claims import PAPER_CLAIMS

    paper = {c.text for c in PAPER_CLAIMS}
    return {"counts": count([r for r in summary if r["target"] in paper]), "summary": summary}


def render(record: dict) -> str:
    """The markdown of the generated section (deterministic in the record)."""
    cases = record["cases"]
    steps = {case_name(c, h): h for c, h in CASES}
    lines = ["Every shipped set's fixed-time controller against the set's PSF on the same plant and reference "
             "(the set's own shaper, if any), on references out of the tuning family, scored on the paper's "
             "claims (ftlm_analysis/claims.py). Cell: wins / ties / losses of the 6 comparative claims x 2 joints "
             "(n/a: no steady state, e.g. on the sine), then the bounds missed (torque: peak torque > 1.25 x "
             "PSF's; barrier: the hub error left k_b) and `failed at t s` if a run stopped (which run).", "",
             "| set | reference | " + " | ".join(cases) + " |", "|---|---|" + "---|" * len(cases)]
    losses: dict[str, set] = {}
    failures: dict[str, int] = {}
    for set_name in record["sets"]:
        for reference in record["references"]:
            cells = []
            for case in cases:
                scored = score_cell(record["cells"][set_name][reference][case], steps[case])
                if "failed" in scored:
                    cells.append("failed at " + ", ".join(f"{t:.3g} s ({'FT' if r == 'fixed_time' else 'PSF'})"
                                                         for r, t in scored["failed"].items()))
                    failures[set_name] = failures.get(set_name, 0) + 1
                    continue
                c = scored["counts"]
                text = f"{c['win']} / {c['tie']} / {c['loss']}" + (f" ({c['n/a']} n/a)" if c["n/a"] else "")
                missed = [r["target"] for r in scored["summary"]
                          if r["kind"] != "lower" and "missed" in r["verdict"]]
                for r in scored["summary"]:
                    if "loss" in r["verdict"]:
                        losses.setdefault(set_name, set()).add(r["target"])
                if missed:
                    text += "; missed: " + ", ".join(_short(m) for m in missed)
                cells.append(text)
            lines.append(f"| `{set_name}` | {reference} | " + " | ".join(cells) + " |")
    total = len(record["references"]) * len(cases)
    lines += ["", "Per set: the cells where a run failed, and the rows lost (on some joint, in some completed "
              "cell; the paper's claims and the vibration RMS and settling rows):", ""]
    for set_name in record["sets"]:
        lost = sorted(losses.get(set_name, ()))
        lines.append(f"* `{set_name}`: failed in {failures.get(set_name, 0)} of {total} cells; lost: "
                     + ("; ".join(lost) if lost else "none"))
    return "\n".join(lines) + "\n"


def _short(target: str) -> str:
    if target.startswith("peak torque"):
        return "torque"
    if "law's f1" in target:
        return "barrier (law's f1)"
    if "hub error" in target:
        return "barrier (hub)"
    return target


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ftlm.studies.generalisation", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help=f"run every cell and record it in {RECORD.relative_to(ROOT)}")
    run.add_argument("--workers", type=int, default=2,
                     help="worker processes (default 2; at most the cores this process may use)")
    run.add_argument("--sets", default=None,
                     help="only these sets (comma-separated), merged into the existing record: a rerun in parts "
                          "(the whole takes about 6 CPU minutes)")
    run.add_argument("--record", type=Path, default=RECORD)
    args = parser.parse_args(argv)
    if args.workers < 1:
        print(f"ftlm: error: --workers {args.workers}: must be >= 1", file=sys.stderr)
        return 1
    known = shipped_sets()
    if args.sets is None:
        record = run_all(workers=args.workers)
    else:
        chosen = [n for n in args.sets.split(",") if n]
        unknown = [n for n in chosen if n not in known]
        if unknown:
            print(f"ftlm: error: --sets: not a shipped set: {', '.join(unknown)} (shipped: {', '.join(known)})",
                  file=sys.stderr)
            return 1
        if not args.record.is_file():
            print(f"ftlm: error: --sets needs the record {args.record} to merge into (run without --sets first)",
                  file=sys.stderr)
            return 1
        record = json.loads(args.record.read_text())
        part = run_all(chosen, workers=args.workers)
        record["cells"].update(part["cells"])
        record["sets"] = [n for n in known if n in record["cells"]]
    args.record.parent.mkdir(parents=True, exist_ok=True)
    write_text(args.record, json.dumps(record, indent=1, allow_nan=False) + "\n", what="generalisation record")
    print(f"ftlm generalisation: wrote {args.record} ({sum(len(r) for s in record['cells'].values() for r in s.values())}"
          " cells)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
