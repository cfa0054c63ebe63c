"""``ftlm sweep --preset shaping-sensitivity``: do the shaped scenarios' targets survive model error?

The shaped scenarios (``ftlm compare --scenario shaped`` / ``virtual-rig-shaped``) shape the
reference for the plant's clamped-hub modes, computed from the very plant that is simulated.
A real shaper is designed from a model that is off. Cases, each run on ``FTLM.ssp`` (the law
as written) and ``FTLM_PSF.ssp`` (PSF), both with the parameter set (``shaped`` by default):

* the shaper's assumed modes off: both natural frequencies (both modes, both joints) times
  0.8, 0.9, 1.1, 1.2 (``MODE_SCALES``; damping ratios kept), the plant as in the set;
* the plant off: Ks1, Ks2 times 0.8 and 1.2, a payload of 0.05 and 0.1 kg at the tip of
  link 2 (``PLANT_CASES``), the shaper kept at the set's (nominal) modes.

Each case's pair is scored on the rows every ``ftlm compare`` comparison scores (the paper's
claims, ftlm_analysis.claims, and compare.COMMON_EXTRA; the same windows, floors and rules). The barrier target
uses ``barrier_margin_min_rad`` (the hub error of the true state): for the law as written the
law's f1 is the hub error, and on the rig the two differ by at most the encoder's resolution.
A run that fails (the barrier guard stops it) fails every target of its case. Writes into the
output folder (default ``results/sweep-shaping-<set>``) the sweep's ``runs.csv`` /
``runs.parquet`` / ``summary.md`` and ``sensitivity.md``, ``sensitivity.json``,
``sensitivity.png``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from ftlm_io.atomic import replacing, write_text
from ftlm_io.errors import FtlmError
from ftlm_batch.spec import RunSpec, SweepSpec, run_id

__all__ = ["MODE_SCALES", "PLANT_CASES", "sensitivity_spec", "sensitivity_runs", "score", "write_outputs"]

MODE_SCALES = (0.8, 0.9, 1.1, 1.2)
PLANT_CASES = (("Ks1 -20 %", "plant.Ks1", 0.8), ("Ks1 +20 %", "plant.Ks1", 1.2),
               ("Ks2 -20 %", "plant.Ks2", 0.8), ("Ks2 +20 %", "plant.Ks2", 1.2),
               ("payload 0.05 kg", "plant.m_payload", 0.05), ("payload 0.1 kg", "plant.m_payload", 0.1))
CONTROLLER, BASELINE = "FTLM", "FTLM_PSF"   # the law as written, PSF (SSP stems)
SHAPED_SETS = ("shaped", "virtual-rig-shaped", "paper-decoupled-shaped")


def cases(parameter_set: str) -> list[tuple[str, str, dict]]:
    """[(case label, group, overrides)] for the set (module doc)."""
    from ..parameter_sets import PARAMETER_SETS, matching_shaper

    values = PARAMETER_SETS[parameter_set]
    out = [("nominal", "nominal", {})]
    for scale in MODE_SCALES:
        shaper = {k: v for k, v in matching_shaper(values, scale).items() if "_omega_" in k}
        out.append((f"modes {100 * (scale - 1):+.0f} %", "assumed modes", shaper))
    defaults = None
    for label, key, factor in PLANT_CASES:
        if key == "plant.m_payload":
            value = factor   # an absolute payload [kg]: the set has none
        else:
            if defaults is None:
                from ..parameter_sets import plant_parameters
                defaults = plant_parameters(values)
            value = getattr(defaults, key.split(".", 1)[1]) * factor
        out.append((label, "plant", {key: value}))
    return out


def sensitivity_spec(build_dir=Path("build"), output=None, parameter_set="shaped", stop_time=20.0,
                     step_size=1e-3, native: bool = False) -> SweepSpec:
    """``native``: run the all-native twins FTLM_native.ssp and FTLM_PSF_native.ssp (the same
    floats as the pythonfmu SSPs, tests/test_native_system.py, in a fraction of the time)."""
    if parameter_set not in SHAPED_SETS:
        raise FtlmError(f"--parameters {parameter_set!r}: the shaping-sensitivity preset needs a shaped set "
                        f"({', '.join(SHAPED_SETS)})")
    output = Path(output) if output is not None else Path("results") / f"sweep-shaping-{parameter_set}"
    spec = SweepSpec(source="preset shaping-sensitivity",
                     ssps=[Path(build_dir) / f"{stem}{'_native' if native else ''}.ssp" for stem in (CONTROLLER, BASELINE)],
                     parameter_set=parameter_set, stop_time=float(stop_time), step_size=float(step_size),
                     output=output)
    spec.label_keys = ("case", "group")
    return spec


def sensitivity_runs(spec: SweepSpec) -> tuple[list[RunSpec], tuple[str, ...]]:
    """The runs, and the parameter names they override (for the sweep's name check)."""
    runs, keys = [], []
    for gi, (label, group, overrides) in enumerate(cases(spec.parameter_set)):
        keys += [k for k in overrides if k not in keys]
        for ssp in spec.ssps:
            labels = {"case": label, "group": group}
            runs.append(RunSpec(index=len(runs), run_id=run_id(ssp, spec, overrides, labels), ssp=ssp,
                                controller=ssp.stem.removesuffix("_native"), grid_index=gi, sample=-1, values={},
                                overrides=dict(overrides), labels=labels))
    return runs, tuple(keys)


def _metrics(row: dict) -> dict:
    from ftlm_analysis.metrics import KEYS

    def value(name):   # an empty cell (no steady state in a short run) is NaN: a loss
        v = row.get(name)
        return math.nan if v is None else float(v)

    m = {k: [value(f"{k}_1"), value(f"{k}_2")] for k in KEYS}
    m["barrier_margin_law_min_rad"] = m["barrier_margin_min_rad"]   # as written: f1 is the hub error
    return m


def scored_rows() -> tuple:
    """The rows every ``ftlm compare`` comparison scores (the paper's claims and the common extra
    rows: compare.comparison_rows)."""
    from .compare import Comparison, comparison_rows

    return comparison_rows(Comparison("fixed_time_as_written", "psf"))


def score(rows: list[dict], spec: SweepSpec) -> list[dict]:
    """Per case: the targets of the shaped scenarios for the law as written against PSF."""
    from ftlm_analysis.metrics import resolution_floors

    from ftlm_analysis.claims import evaluate

    floors = resolution_floors(step_size=spec.step_size)
    out = []
    for label, group, overrides in cases(spec.parameter_set):
        pair = {r["controller"]: r for r in rows if r.get("case") == label}
        entry = {"case": label, "group": group, "overrides": overrides}
        missing = [c for c in (CONTROLLER, BASELINE) if c not in pair]
        failed = [f"{c}: {pair[c]['status']}: {pair[c].get('error') or ''}" for c in pair
                  if pair[c]["status"] != "ok"]
        if missing or failed:
            entry.update(targets=[], all_hold=False,
                         problem="; ".join(failed + [f"{c}: no run" for c in missing]))
        else:
            metrics = {"fixed_time_as_written": _metrics(pair[CONTROLLER]), "psf": _metrics(pair[BASELINE])}
            targets = evaluate(scored_rows(), metrics, "fixed_time_as_written", "psf", floors)
            entry.update(targets=targets, all_hold=all(all(t["holds"]) for t in targets))
        out.append(entry)
    return out


def _rows_of_table(scored: list[dict]):
    """(target label, [(case, holds both joints, worst text)]) rows, steady-state windows folded."""
    rows = []
    for text, key, kind, bound, *_ in scored_rows():
        cells = []
        for entry in scored:
            mine = [t for t in entry["targets"] if t["target"] == text]
            if not mine:
                cells.append((entry["case"], False, "run failed"))
                continue
            holds = all(all(t["holds"]) for t in mine)
            if kind == "margin>0":
                worst = min(min(t["values"]) for t in mine)
                cells.append((entry["case"], holds, f"{worst:.3f} rad"))
                continue
            ratios = [r for t in mine for r in t["ratio"] if r is not None]
            ties = sum(o == "tie" for t in mine for o in t["outcome"])
            cell = f"{max(ratios):.4g}" if len(ratios) == 2 * len(mine) else "n/a"
            cells.append((entry["case"], holds, cell + (f" ({ties} tie)" if ties else "")))
        rows.append((text, cells))
    return rows


def write_outputs(scored: list[dict], spec: SweepSpec) -> dict:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    import numpy as np

    table = _rows_of_table(scored)
    case_labels = [e["case"] for e in scored]
    fig = Figure(figsize=(1.0 + 0.95 * len(case_labels), 0.6 + 0.55 * len(table)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    grid = np.array([[1.0 if holds else 0.0 for _, holds, _ in cells] for _, cells in table])
    ax.imshow(grid, cmap=ListedColormap(["#f4a6a6", "#a8dba8"]), vmin=0, vmax=1, aspect="auto")
    for i, (_, cells) in enumerate(table):
        for j, (_, holds, text) in enumerate(cells):
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(case_labels)), case_labels, rotation=35, ha="right", fontsize=8)
    ax.set_yticks(range(len(table)), [t for t, _ in table], fontsize=8)
    ax.set_title(f"Shaped reference, law as written vs PSF ({spec.parameter_set}): targets per case\n"
                 "green holds on both joints (every steady-state window); cell: worst FT/PSF ratio "
                 "(margin for the barrier)", fontsize=9)
    fig.tight_layout()
    figure = spec.output / "sensitivity.png"
    with replacing(figure) as tmp:
        fig.savefig(tmp, dpi=120)

    md = [f"# Shaping sensitivity: {spec.parameter_set}", "",
          f"The law as written (`FTLM.ssp`) against PSF (`FTLM_PSF.ssp`), parameter set `{spec.parameter_set}`, "
          f"{spec.stop_time:g} s at h = {spec.step_size:g} s; targets of `ftlm compare --scenario "
          f"{spec.parameter_set}` (windows 1-4 s, resolution floors). Cell: worst ratio FT / PSF over both "
          "joints (and windows); 'yes' = holds on both joints.", "",
          "| target | " + " | ".join(case_labels) + " |", "|---|" + "---|" * len(case_labels)]
    for text, cells in table:
        md.append(f"| {text} | " + " | ".join(f"{'yes' if h else 'NO'} {t}" for _, h, t in cells) + " |")
    md.append("| **all targets** | " + " | ".join("**yes**" if e["all_hold"] else "**NO**" for e in scored) + " |")
    problems = [f"* {e['case']}: {e['problem']}" for e in scored if e.get("problem")]
    if problems:
        md += ["", "Failed runs:", ""] + problems
    md.append("\n![sensitivity](sensitivity.png)\n")
    report = spec.output / "sensitivity.md"
    write_text(report, "\n".join(md))
    write_text(spec.output / "sensitivity.json", json.dumps(
        {"parameter_set": spec.parameter_set, "cases": scored}, indent=2, allow_nan=False, default=str) + "\n")
    return {"figure": figure, "report": report, "holding": [e["case"] for e in scored if e["all_hold"]],
            "lines": [f"{e['case']}: {_verdict(e)}" for e in scored]}


def _verdict(entry: dict) -> str:
    if entry.get("problem"):
        return f"run failed ({entry['problem']})"
    if entry["all_hold"]:
        return "all targets hold"
    return "not holding: " + ", ".join(dict.fromkeys(t["target"] for t in entry["targets"] if not all(t["holds"])))
