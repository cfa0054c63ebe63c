"""``ftlm compare``, the main job: both controllers on the same plant, side by side.

Builds the SSPs if they are missing, runs ``build/FTLM.ssp`` (fixed-time) and
``build/FTLM_PSF.ssp`` (PSF) with the scenario's parameter set through our
master, and writes into the output folder:

* ``fixed_time.csv``, ``psf.csv``: every connector, fmpy's CSV format;
* ``fig3_tracking.png`` ... ``fig6_control_input.png``: the paper's Figs. 3-6;
* ``metrics.json``: the metrics of :mod:`ftlm_analysis.metrics` per controller;
* ``metrics.md``: the same as a table, beside the paper's numbers.

Each CSV is complete on disk before the next run starts, so a failure in the
second run keeps the first.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from . import paper
from .figures import write_figures
from .metrics import KEYS, run_metrics

# scenario -> (parameter set, paper numbers, title)
SCENARIOS = {
    "paper-simulation": ("paper-simulation", paper.SIMULATION, "paper Section 4 simulation"),
}
CONTROLLERS = {"fixed_time": "FTLM.ssp", "psf": "FTLM_PSF.ssp"}


def add_arguments(parser) -> None:
    parser.add_argument("--scenario", choices=sorted(SCENARIOS), default="paper-simulation")
    parser.add_argument("--build-dir", type=Path, default=Path("build"),
                        help="where the FMUs and SSPs are (built there if missing)")
    parser.add_argument("--output-dir", type=Path, default=None,
                        help="default: results/compare")
    parser.add_argument("--stop-time", type=float, default=None, help="default: the SSP's (20 s)")
    parser.add_argument("--step-size", type=float, default=None, help="default: the SSP's (1 ms)")
    parser.add_argument("--quiet", action="store_true")


def run(args) -> int:
    from ssp.build import build_all
    from ssp.master import simulate
    from ssp.parameter_sets import PARAMETER_SETS

    parameter_set, claims, title = SCENARIOS[args.scenario]
    out_dir = args.output_dir or Path("results") / "compare"
    out_dir.mkdir(parents=True, exist_ok=True)
    ssps = {name: args.build_dir / file for name, file in CONTROLLERS.items()}
    if not all(path.exists() for path in ssps.values()):
        _say(args, f"building FMUs and SSPs into {args.build_dir}")
        build_all(args.build_dir)

    values = PARAMETER_SETS[parameter_set]
    k_b = [values["controller.k_b_1"], values["controller.k_b_2"]]
    runs = {}
    for name, ssp_path in ssps.items():
        _say(args, f"running {ssp_path} ({name}, parameter set {parameter_set})")
        result = simulate(ssp_path, stop_time=args.stop_time, step_size=args.step_size,
                          parameter_set=parameter_set, output=out_dir / f"{name}.csv",
                          progress=not args.quiet)
        _say(args, str(result))
        runs[name] = load_run(result.output)

    metrics = {name: run_metrics(**_metric_inputs(run), k_b=k_b) for name, run in runs.items()}
    document = {"scenario": args.scenario, "controllers": metrics}
    _write_atomic(out_dir / "metrics.json", json.dumps(document, indent=2, allow_nan=False) + "\n")
    _write_atomic(out_dir / "metrics.md", metrics_table(args.scenario, title, metrics, claims))
    figures = write_figures(runs, out_dir, f" ({title})")
    _say(args, f"wrote {out_dir / 'metrics.json'}, {out_dir / 'metrics.md'} and {len(figures)} figures")
    return 0


def load_run(csv_path: Path) -> dict[str, np.ndarray]:
    """The signals the metrics and figures need, from one result CSV."""
    from fmpy.util import read_csv

    data = read_csv(str(csv_path))

    def pair(component, template):
        return np.vstack([data[f"{component}.{template.format(j)}"] for j in (1, 2)])

    return {
        "time": np.asarray(data["time"]),
        "theta": pair("plant", "theta{}"),
        "alpha": pair("plant", "alpha{}"),
        "theta_ref": pair("reference", "theta{}_ref"),
        "dtheta_ref": pair("reference", "dtheta{}_ref"),
        "tau": pair("controller", "tau{}"),
    }


def _metric_inputs(run):
    return {key: run[key] for key in ("time", "theta", "theta_ref", "dtheta_ref", "alpha", "tau")}


def metrics_table(scenario: str, title: str, metrics: dict, claims: dict) -> str:
    """Markdown: one row per metric and joint, ours beside the paper's."""
    lines = [
        f"# Comparison: {scenario} ({title})",
        "",
        "Fixed-time (FT) against PSF on the same plant; [joint/link 1, joint/link 2].",
        "Definitions: `ftlm_analysis/metrics.py`. Paper numbers: Section 4.2 / Table 2"
        " (blank where the paper gives none).",
        "",
        "| metric | joint | FT (ours) | PSF (ours) | FT / PSF | FT (paper) | PSF (paper) |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in KEYS:
        for joint in range(2):
            ft = metrics["fixed_time"][key][joint]
            psf = metrics["psf"][key][joint]
            ratio = ft / psf if psf not in (0.0,) and math.isfinite(psf) else math.nan
            lines.append(
                f"| {key} | {joint + 1} | {_fmt(ft)} | {_fmt(psf)} | {_fmt(ratio)} | "
                f"{_fmt(_claim(claims, 'fixed_time', key, joint))} | {_fmt(_claim(claims, 'psf', key, joint))} |"
            )
    return "\n".join(lines) + "\n"


def _claim(claims, controller, key, joint):
    values = claims.get(controller, {}).get(key)
    return None if values is None else values[joint]


def _fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a"
    return f"{value:.4g}"


def _write_atomic(path: Path, text: str) -> None:
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def _say(args, text: str) -> None:
    if not args.quiet:
        print(f"ftlm compare: {text}", flush=True)
