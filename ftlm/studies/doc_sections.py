"""Every generated section of README.md and docs/*.md, rewritten from recorded runs.

    .venv/bin/python -m ftlm.studies.doc_sections --run all   # rerun everything, record, rewrite the sections
    .venv/bin/python -m ftlm.studies.doc_sections             # rewrite the sections from the records
    .venv/bin/python -m ftlm.studies.doc_sections --check     # exit 1 if a section differs from its record

``--run``: ``ftlm compare --scenario X`` for every scenario (through our master, the FMUs of
``--build-dir``, two scenarios at a time), recorded in docs/generated/compare.json (the metrics
the claims read, per run); the generalisation study (ftlm.studies.generalisation) in
docs/generated/generalisation.json; the shaping-sensitivity sweeps (``ftlm sweep --preset
shaping-sensitivity``, on the native twins) in docs/generated/sensitivity.json. The sections are
rendered from the records alone (this module and ftlm.studies.doc_tables), so a test can check,
cheaply, that each document says what its record says and that a rerun of part of a record
gives the same floats.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from ftlm_io.atomic import write_text
from ftlm_io.doc_sections import replace_section, section
from ftlm_io.errors import FtlmError

ROOT = Path(__file__).resolve().parents[2]
COMPARE_RECORD = ROOT / "docs" / "generated" / "compare.json"
SENSITIVITY_RECORD = ROOT / "docs" / "generated" / "sensitivity.json"
#: the shaping-sensitivity sweeps docs/reproduction.md shows: parameter set -> figure it copies
SENSITIVITY_SETS = {"shaped": "shaping_sensitivity_shaped.png",
                    "virtual-rig-shaped": "shaping_sensitivity_virtual_rig.png"}
COMMAND = "python -m ftlm.studies.doc_sections"
#: a claim verdict's letter in the tables
LETTER = {"win": "W", "tie": "T", "loss": "L", "met": "ok", "missed": "MISSED", "n/a": "n/a"}


def _record_keys() -> list[str]:
    from .generalisation import _metric_keys

    return _metric_keys()


def record_compare(documents: dict) -> dict:
    """The compare record from each scenario's metrics.json document."""
    keys = set(_record_keys())
    out = {}
    for name, d in documents.items():
        out[name] = {
            "title": d["title"], "floors": d["floors"],
            "runs": {run: {"label": m["label"], "parameter_set": m["parameter_set"],
                           "metrics": {k: v for k, v in m.items() if k in keys},
                           "against_command": m["against_command"], "shaper_delay_s": m["shaper_delay_s"]}
                     for run, m in d["controllers"].items()},
            "comparisons": [{"controller": c["controller"], "baseline": c["baseline"],
                             "targets_list": c["targets_list"]} for c in d["comparisons"]]}
    return out


def _scored(scenario: dict, comparison: dict) -> dict:
    from ftlm_analysis.claims import PAPER_CLAIMS, count, evaluate, headline, summarise

    from .compare import Comparison, comparison_rows

    c = Comparison(comparison["controller"], comparison["baseline"], comparison["targets_list"])
    metrics = {run: {k: [float("nan") if v is None else v for v in vs] for k, vs in r["metrics"].items()}
               for run, r in scenario["runs"].items()}
    summary = summarise(evaluate(comparison_rows(c), metrics, c.controller, c.baseline, scenario["floors"]))
    paper = [r for r in summary if r["target"] in {x.text for x in PAPER_CLAIMS}]
    return {"summary": summary, "paper": paper, "counts": count(paper), "headline": headline(paper)}


def render_claims(record: dict) -> str:
    """Markdown: per scenario and comparison, the paper's claims' verdicts and the headline."""
    from ftlm_analysis.claims import PAPER_CLAIMS

    from .compare import COMMON_EXTRA

    texts = [c.text for c in PAPER_CLAIMS]
    added = [row[0] for row in COMMON_EXTRA[:2]]   # vibration RMS and settling: rows every comparison adds
    short = ["max track", "max vib", "track p-p", "ss track", "ss vib", "ss vib p-p", "torque <= 1.25x", "hub in k_b"]
    short_added = ["(vib RMS)", "(vib settling)"]
    lines = ["Verdict per claim, link 1 / link 2: W win, T tie (the difference is within the resolution floor: "
             "0.00088 / 0.0018 deg tracking, 0.05 deg vibration), L loss; bounds: ok / MISSED. Steady-state "
             "claims fold the 1-4 s windows (a win only if won in all). Claims: ftlm_analysis/claims.py; "
             "full tables: `ftlm compare --scenario X` (metrics.md). The counts are of the paper's claims; "
             "the last two columns, in parentheses, are rows every comparison adds (not counted).", "",
             "| scenario | controller vs baseline | " + " | ".join(short) + " | wins / ties / losses | "
             + " | ".join(short_added) + " |",
             "|---|---|" + "---|" * (len(short) + 1 + len(short_added))]
    letter = LETTER
    for name, scenario in record.items():
        for comparison in scenario["comparisons"]:
            scored = _scored(scenario, comparison)
            verdicts = {r["target"]: r["verdict"] for r in scored["summary"]}
            c = scored["counts"]
            cell = lambda t: "/".join(letter[v] for v in verdicts[t])
            lines.append(f"| `{name}` | `{comparison['controller']}` vs `{comparison['baseline']}` | "
                         + " | ".join(cell(t) for t in texts)
                         + f" | {c['win']} / {c['tie']} / {c['loss']} | " + " | ".join(cell(t) for t in added) + " |")
    return "\n".join(lines) + "\n"


def render_against_command(record: dict) -> str:
    """Markdown: every run's tracking against the command the user gave (the unshaped reference)."""
    from ftlm_analysis.metrics import window_key

    f = lambda pair: " / ".join(f"{v:.3g}" for v in pair)
    lines = ["Against the command (the reference with its shaper off): max error, steady-state error (2 s "
             "window), and the time after each edge until the error stays within 0.5 deg (worst edge); "
             "deg and s, joint 1 / joint 2. The paper's fixed-time law: max 2.1 / 0.7 deg (Sec. 4.2 "
             "simulation), 11.56 / 0.71 deg (Table 2 experiment).", "",
             "| scenario | run | shaper delay [s] | max error [deg] | ss error 2 s [deg] | within 0.5 deg after [s] |",
             "|---|---|---|---|---|---|"]
    for name, scenario in record.items():
        for run, r in scenario["runs"].items():
            a = r["against_command"]
            lines.append(f"| `{name}` | `{run}` | {f(r['shaper_delay_s'])} | {f(a['tracking_error_max_deg'])} | "
                         f"{f(a[window_key('tracking_error_steady_state_deg', 2.0)])} | "
                         f"{f(a['tracking_settling_time_s'])} |")
    return "\n".join(lines) + "\n"


def render_default(record: dict) -> str:
    """Markdown: what ``ftlm compare`` (scenario ``default``, the FMUs' start values) measured,
    against PSF on the same reference and on the shaper of its own loop, and the paper's law as
    written beside it; every number from the record."""
    scenario = record["default"]
    runs = scenario["runs"]
    m = lambda run, key: runs[run]["metrics"][key]
    f = lambda pair: " / ".join(f"{v:.3g}" for v in pair)
    ratio = lambda a, b, key: " / ".join(f"{y / x:.3g}" for x, y in zip(m(a, key), m(b, key)))
    scored = {(c["controller"], c["baseline"]): _scored(scenario, c)["headline"] for c in scenario["comparisons"]}
    ft, psf, own, written = "fixed_time_default", "psf", "psf_own_loop_shaper", "fixed_time_as_written"
    return "\n".join([
        f"`ftlm compare` (scenario `default`: FTLM.ssp and FTLM_PSF.ssp with no parameter set, the FMUs' start "
        f"values, 20 s at 1 ms; values link 1 / link 2): the fixed-time law's max tracking error is "
        f"{f(m(ft, 'tracking_error_max_deg'))} deg against PSF's {f(m(psf, 'tracking_error_max_deg'))} deg on "
        f"the same shaped reference ({ratio(ft, psf, 'tracking_error_max_deg')} x lower), its max link deflection "
        f"{f(m(ft, 'vibration_max_deg'))} deg against {f(m(psf, 'vibration_max_deg'))} deg, its peak torque "
        f"{f(m(ft, 'torque_peak_Nm'))} N m against {f(m(psf, 'torque_peak_Nm'))} N m. The paper's claims: "
        f"{scored[(ft, psf)]} against PSF on the same reference; {scored[(ft, own)]} against PSF on the shaper "
        f"of its own loop (max tracking error {f(m(own, 'tracking_error_max_deg'))} deg). The paper's law as "
        f"written (explicit, no delay: `--parameters shaped`) on the same reference: max tracking error "
        f"{f(m(written, 'tracking_error_max_deg'))} deg, peak torque {f(m(written, 'torque_peak_Nm'))} N m; "
        f"{scored[(written, psf)]} against PSF. The shaper delays the reference by "
        f"{runs[ft]['shaper_delay_s'][0]:.3g} s against the unshaped command."]) + "\n"


def record_sensitivity(document: dict) -> dict:
    """What the sensitivity table reads of one sweep's sensitivity.json: per case, the verdict
    and, per target and window, both runs' values, the ratio, the outcome and whether it holds."""
    keep = ("target", "metric", "kind", "window_s", "values", "baseline_values", "ratio", "outcome", "holds")
    return {"cases": [{"case": c["case"], "group": c["group"], "all_hold": c["all_hold"],
                       **({"problem": c["problem"]} if c.get("problem") else {}),
                       "targets": [{k: t[k] for k in keep if k in t} for t in c["targets"]]}
                      for c in document["cases"]]}


def render_sensitivity(record: dict, parameter_set: str) -> str:
    """Markdown: the shaping-sensitivity table of one set, as ``ftlm sweep --preset
    shaping-sensitivity`` writes it (worst FT / PSF ratio over joints and windows per target and case)."""
    from .shaping_sensitivity import _rows_of_table

    scored = record[parameter_set]["cases"]
    labels = [c["case"] for c in scored]
    lines = [f"`ftlm sweep --preset shaping-sensitivity --parameters {parameter_set}`: cell = worst ratio FT / PSF "
             "over both joints and the steady-state windows (the hub-error margin for the bound), `yes` where the "
             "claim holds on both joints in every window, `(n tie)` counts ties.", "",
             "| target | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for text, cells in _rows_of_table(scored):
        lines.append(f"| {text} | " + " | ".join(f"{'yes' if h else '**NO**'} {c}" for _, h, c in cells) + " |")
    lines.append("| **all targets** | " + " | ".join("yes" if c["all_hold"] else "**NO**" for c in scored) + " |")
    problems = [f"* {c['case']}: {c['problem']}" for c in scored if c.get("problem")]
    return "\n".join(lines + (["", "Failed runs:", ""] + problems if problems else [])) + "\n"


def sections() -> dict:
    """(document, section name) -> rendered text, from the records."""
    from . import doc_tables
    from .generalisation import RECORD, render

    compare = json.loads(COMPARE_RECORD.read_text())
    generalisation = json.loads(RECORD.read_text())
    claims = render_claims(compare)
    return {("docs/reproduction.md", "claims"): claims,
            ("README.md", "claims"): claims,
            ("README.md", "default"): render_default(compare),
            ("docs/ssp.md", "default"): render_default(compare),
            ("docs/reproduction.md", "against-command"): render_against_command(compare),
            ("docs/reproduction.md", "generalisation"): render(generalisation),
            **{key: table(compare) for key, table in doc_tables.SECTIONS.items()},
            **({("docs/reproduction.md", f"sensitivity-{name}"): render_sensitivity(sensitivity, name)
                for name in SENSITIVITY_SETS} if (sensitivity := _sensitivity_record()) else {})}


def _sensitivity_record() -> dict | None:
    return json.loads(SENSITIVITY_RECORD.read_text()) if SENSITIVITY_RECORD.is_file() else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n")[0].rstrip("."))
    parser.add_argument("--run", nargs="?", const="all", choices=("all", "compare", "generalisation", "sensitivity"),
                        help="rerun first: every scenario, the generalisation study and the shaping-sensitivity "
                             "sweeps (all), or one of them")
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if a section is stale")
    parser.add_argument("--scenarios", default=None,
                        help="with --run compare: only these scenarios (comma-separated); the record is then "
                             "built from every scenario's metrics.json under --results, and keeps the recorded "
                             "entry of a scenario that has none there")
    parser.add_argument("--build-dir", type=Path, default=ROOT / "build")
    parser.add_argument("--results", type=Path, default=ROOT / "results" / "doc-sections",
                        help="where --run's ftlm compare writes its folders")
    args = parser.parse_args(argv)
    try:
        if args.run:
            _rerun(args)
        stale = []
        for (document, name), text in sections().items():
            path = ROOT / document
            if args.check:
                if section(path, name).strip("\n") != text.strip("\n"):
                    stale.append(f"{document} [{name}]")
            elif replace_section(path, name, text):
                print(f"ftlm doc-sections: rewrote {document} [{name}]", flush=True)
        if stale:
            print(f"ftlm: error: stale generated sections: {', '.join(stale)} (run {COMMAND})", file=sys.stderr)
            return 1
    except (FtlmError, OSError, KeyError, json.JSONDecodeError) as e:
        print(f"ftlm: error: {e}", file=sys.stderr)
        return 1
    return 0


def _rerun(args) -> None:
    from ftlm_batch.workers import cap_workers

    from .compare import SCENARIOS, build_is_stale
    from .generalisation import RECORD, run_all

    if args.run in ("all", "generalisation"):
        record = run_all()
        write_text(RECORD, json.dumps(record, indent=1, allow_nan=False) + "\n", what="generalisation record")
        print(f"ftlm doc-sections: ran the generalisation study -> {RECORD}", flush=True)
    if args.run in ("all", "sensitivity"):
        _rerun_sensitivity(args)
    if args.run not in ("all", "compare"):
        return
    chosen = list(SCENARIOS) if args.scenarios is None else [n for n in args.scenarios.split(",") if n]
    unknown = [n for n in chosen if n not in SCENARIOS]
    if unknown:
        raise FtlmError(f"--scenarios: unknown scenario(s) {', '.join(unknown)} (known: {', '.join(SCENARIOS)})")
    # build once here: the scenarios then run two at a time, and two rebuilds of one folder would race
    ssp_files = sorted({r.ssp for s in SCENARIOS.values() for r in s.runs.values()})
    if stale := build_is_stale(args.build_dir, ssp_files):
        from ftlm.build import build_all

        print(f"ftlm doc-sections: building into {args.build_dir} ({stale})", flush=True)
        build_all(args.build_dir)
    tasks = [(name, str(args.build_dir), str(args.results / name)) for name in chosen]
    workers = min(cap_workers(2), len(tasks))
    failed = []
    with contextlib.ExitStack() as stack:
        if workers > 1:
            import multiprocessing

            pool = stack.enter_context(multiprocessing.get_context("spawn").Pool(workers))
            outcomes = pool.imap(_compare_scenario, tasks)
        else:
            outcomes = map(_compare_scenario, tasks)
        for name, rc in outcomes:
            print(f"ftlm doc-sections: ran scenario {name}" + ("" if rc == 0 else f" (exit {rc})"), flush=True)
            if rc != 0:
                failed.append(name)
    if failed:
        raise FtlmError(f"ftlm compare --scenario {', '.join(failed)} failed")
    # a scenario not rerun and without a metrics.json under --results keeps its recorded entry
    recorded = json.loads(COMPARE_RECORD.read_text()) if COMPARE_RECORD.is_file() else {}
    record = {}
    for name in SCENARIOS:
        path = args.results / name / "metrics.json"
        if path.is_file():
            record[name] = record_compare({name: json.loads(path.read_text())})[name]
        elif name in recorded and name not in chosen:
            record[name] = recorded[name]
        else:
            raise FtlmError(f"{path}: missing (run {COMMAND} --run compare --scenarios {name})")
    COMPARE_RECORD.parent.mkdir(parents=True, exist_ok=True)
    write_text(COMPARE_RECORD, json.dumps(record, indent=1, allow_nan=False) + "\n", what="compare record")


def _compare_scenario(task) -> tuple[str, int]:
    """``ftlm compare --scenario NAME`` into its folder (a worker process's task)."""
    from .compare import add_arguments, run

    name, build_dir, output_dir = task
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return name, run(parser.parse_args(["--scenario", name, "--build-dir", build_dir, "--output-dir", output_dir,
                                        "--quiet"]))


def _rerun_sensitivity(args) -> None:
    """``ftlm sweep --preset shaping-sensitivity`` of each set, on the native twins (the same floats)."""
    import shutil

    from ftlm_batch.sweep import run_sweep

    from ..parameter_sets import PARAMETER_SETS
    from .shaping_sensitivity import score, sensitivity_runs, sensitivity_spec, write_outputs

    record = {}
    for name, figure in SENSITIVITY_SETS.items():
        out = args.results / f"sensitivity-{name}"
        if out.is_dir():   # a sweep skips the run ids it finds: a rerun must not reuse old rows
            shutil.rmtree(out)
        spec = sensitivity_spec(args.build_dir, out, name, native=True)
        missing = [str(p) for p in spec.ssps if not p.is_file()]
        if missing:
            raise FtlmError(f"{', '.join(missing)}: missing (run ftlm build)")
        runs, keys = sensitivity_runs(spec)
        report = run_sweep(spec, runs, extra_keys=keys, quiet=True, parameter_sets=PARAMETER_SETS)
        written = write_outputs(score(report.rows, spec), spec)
        record[name] = record_sensitivity(json.loads((out / "sensitivity.json").read_text()))
        shutil.copyfile(written["figure"], ROOT / "docs" / "figures" / figure)
        print(f"ftlm doc-sections: ran the shaping-sensitivity sweep of {name}", flush=True)
    write_text(SENSITIVITY_RECORD, json.dumps(record, indent=1, allow_nan=False) + "\n", what="sensitivity record")


if __name__ == "__main__":
    raise SystemExit(main())
