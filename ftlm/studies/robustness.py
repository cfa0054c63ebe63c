"""``ftlm study robustness``: which controller configuration survives which coupling and step size.

The sampled-data question the paper's continuous-time proof leaves open. Every
configuration (``CONFIGURATIONS``: the law as written, each shipped fixed-time set, PSF; the
rig sets carry the virtual rig's sensor models) runs on its SSP under both couplings of the
master (Gauss-Seidel, and Jacobi: the one-step torque delay of libcosim and fmpy's
simulate_ssp, bit-identical to libcosim) at every step size of ``STEP_SIZES``, 20 s on the
paper's reference. On the sweep machinery (:mod:`ftlm_batch`): local worker processes or a
Dask cluster (``--scheduler``), results resumable in ``<output>/runs.csv``.

The shaped-reference rows feed the controller the input-shaped reference (ZVD at the
plant's first clamped-hub mode, ZV at the second); their errors are against the shaped reference.

Per run (``ftlm_batch.sweep.execute``): completed or not (the time of the refused step),
the barrier margin min_t (k_b_i - |f1_i|) with the law's own f1 (what its barrier guard
checks; the hub error against the set's k_b for PSF), the steady-state tracking error and the
vibration of ``ftlm_analysis.metrics`` on the plant's true state.

Writes ``<output>/runs.csv`` (and the sweep's summary), the report (default
``<output>/robustness.md``; ``--report docs/robustness.md`` regenerates the document) and its
figure ``figures/robustness_margin.png`` beside the report.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ftlm_io.atomic import replacing, write_text
from ftlm_io.errors import FtlmError

__all__ = ["CONFIGURATIONS", "STEP_SIZES", "COUPLINGS", "robustness_spec", "robustness_runs", "write_report",
           "add_arguments", "run"]

#: key -> (label, SSP stem, parameter set, overrides). A configuration whose set the SSP does
#: not ship is left out and named in the report (a set another branch adds runs here once it
#: is shipped). The shaped rows are the input-shaped reference (ZVD + ZV at the plant's
#: clamped-hub modes, parameter sets shaped, virtual-rig-shaped, paper-decoupled-shaped,
#: robust-shaped).
def _nominal_scaled(factor: float) -> dict:
    """The default controller's nominal hub model (J_n, B_n) off by ``factor`` - 1."""
    from ftlm_controller.sampled import SampledData

    d = SampledData().as_dict()
    return {f"controller.{k}": d[k] * factor for k in ("nominal_inertia_1", "nominal_inertia_2",
                                                        "nominal_damping_1", "nominal_damping_2")}


#: the SSPs' default binding: the FMUs' start values (ftlm.systems.DEFAULT_SET)
DEFAULTS = "defaults"

CONFIGURATIONS = {
    # what every importer runs: the FMUs' start values (the sampled law, implicit with the
    # computation delay, on the shaped reference), and the same with one choice undone
    "default": ("default: the FMUs' start values (implicit + delay, shaped reference)", "FTLM", DEFAULTS, {}),
    "default-no-delay": ("default without the computation delay (implicit, direct feedthrough)", "FTLM", DEFAULTS,
                         {"controller.computation_delay": 0}),
    "default-nominal-minus-30": ("default, nominal model J_n, B_n -30 %", "FTLM", DEFAULTS, _nominal_scaled(0.7)),
    "default-nominal-plus-30": ("default, nominal model J_n, B_n +30 %", "FTLM", DEFAULTS, _nominal_scaled(1.3)),
    "psf-default": ("PSF, the FMUs' start values (shaped reference)", "FTLM_PSF", DEFAULTS, {}),
    "as-written": ("law as written (paper-simulation)", "FTLM", "paper-simulation", {}),
    "paper-experiment": ("law as written, Sec. 5.2 gains (paper-experiment)", "FTLM", "paper-experiment", {}),
    "tuned-simulation": ("variant, tuned-simulation", "FTLM", "tuned-simulation", {}),
    "robust-simulation": ("variant, robust-simulation", "FTLM", "robust-simulation", {}),
    "robust-shaped": ("variant, shaped reference, robust-shaped", "FTLM", "robust-shaped", {}),
    "shaped": ("law as written, shaped reference (shaped)", "FTLM", "shaped", {}),
    "paper-decoupled": ("law as written, decoupled link 2 (paper-decoupled)", "FTLM", "paper-decoupled", {}),
    "paper-decoupled-shaped": ("law as written, decoupled, shaped (paper-decoupled-shaped)", "FTLM",
                               "paper-decoupled-shaped", {}),
    "psf": ("PSF (paper-simulation)", "FTLM_PSF", "paper-simulation", {}),
    "psf-shaped": ("PSF, shaped reference (shaped)", "FTLM_PSF", "shaped", {}),
    "virtual-rig": ("rig: law as written (virtual-rig)", "FTLM", "virtual-rig", {}),
    "tuned-virtual-rig": ("rig: variant, tuned-virtual-rig", "FTLM", "tuned-virtual-rig", {}),
    "virtual-rig-shaped": ("rig: law as written, shaped (virtual-rig-shaped)", "FTLM", "virtual-rig-shaped", {}),
    "psf-virtual-rig": ("rig: PSF (virtual-rig)", "FTLM_PSF", "virtual-rig", {}),
    "psf-virtual-rig-shaped": ("rig: PSF, shaped (virtual-rig-shaped)", "FTLM_PSF", "virtual-rig-shaped", {}),
    # PSF on the shaper of its own closed loop (parameter_sets.psf_loop_shaper), as ftlm compare scores it
    "psf-shaped-psf-loop": ("PSF, shaper for its own loop (shaped-psf-loop)", "FTLM_PSF", "shaped-psf-loop", {}),
    "psf-virtual-rig-shaped-psf-loop": ("rig: PSF, shaper for its own loop (virtual-rig-shaped-psf-loop)", "FTLM_PSF",
                                        "virtual-rig-shaped-psf-loop", {}),
}
COUPLINGS = ("gauss-seidel", "jacobi")
STEP_SIZES = (0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3)
LABEL_KEYS = ("configuration", "parameter_set", "coupling", "step_size")


def _ssp_sets(path: Path) -> set[str]:
    from ssp.package import SSPPackage

    with SSPPackage(path) as pkg:
        return set(pkg.available_sets)


def map_ssps(build_dir: Path) -> list[Path]:
    """The SSPs the map runs: the all-native twins FTLM_native.ssp and FTLM_PSF_native.ssp where
    both are built (the same floats as the pythonfmu SSPs, tests/test_out_of_the_box.py and
    tests/test_native_system.py, in a fraction of the time), else FTLM.ssp and FTLM_PSF.ssp."""
    native = [Path(build_dir) / "FTLM_native.ssp", Path(build_dir) / "FTLM_PSF_native.ssp"]
    return native if all(p.is_file() for p in native) else [Path(build_dir) / "FTLM.ssp",
                                                            Path(build_dir) / "FTLM_PSF.ssp"]


def _stem(path: Path) -> str:
    """The configuration's SSP stem (FTLM, FTLM_PSF) of a map SSP, native twin or not."""
    return Path(path).stem.removesuffix("_native")


def robustness_spec(build_dir: Path, output: Path, stop_time: float = 20.0):
    from ftlm_batch.spec import SweepSpec

    spec = SweepSpec(source="study robustness", ssps=map_ssps(build_dir), stop_time=float(stop_time),
                     output=Path(output))
    spec.label_keys = LABEL_KEYS
    return spec


def robustness_runs(spec, configurations=tuple(CONFIGURATIONS), couplings=COUPLINGS, step_sizes=STEP_SIZES):
    """(runs, {configuration key: why it was left out})."""
    from ftlm_batch.spec import RunSpec, run_id

    ssps = {_stem(p): p for p in spec.ssps}
    shipped = {stem: _ssp_sets(path) for stem, path in ssps.items()}
    runs, missing = [], {}
    for gi, key in enumerate(configurations):
        if key not in CONFIGURATIONS:
            raise FtlmError(f"study robustness: unknown configuration {key!r} (known: {', '.join(CONFIGURATIONS)})")
        label, stem, parameter_set, overrides = CONFIGURATIONS[key]
        if parameter_set not in shipped[stem]:
            missing[key] = f"{ssps[stem].name} ships no parameter set {parameter_set!r}"
            continue
        for coupling in couplings:
            for h in step_sizes:
                experiment = {"parameter_set": parameter_set, "coupling": coupling, "step_size": float(h)}
                labels = {"configuration": key, **experiment}
                runs.append(RunSpec(index=len(runs), run_id=run_id(ssps[stem], spec, overrides, labels, experiment),
                                    ssp=ssps[stem], controller=stem, grid_index=gi, sample=-1, values={},
                                    overrides=dict(overrides), labels=labels, experiment=experiment))
    return runs, missing


# -- the report ----------------------------------------------------------------------------------
def known_sets() -> dict:
    """Our parameter sets, and the default binding's barrier (the fixed-time controller's start
    values k_b, which also score PSF's hub error), for the barrier margins."""
    from ftlm_controller.gains import FixedTimeGains

    from ..parameter_sets import PARAMETER_SETS

    gains = FixedTimeGains()
    return {**PARAMETER_SETS, DEFAULTS: {"controller.k_b_1": gains.k_b_1, "controller.k_b_2": gains.k_b_2}}


def _k_b(parameter_set):
    values = known_sets().get(parameter_set, {})
    return [values.get(f"controller.k_b_{j}", math.nan) for j in (1, 2)]


def margins(row) -> list[float]:
    """The law's margin per joint [rad] (fixed-time), else the hub error's (PSF)."""
    law = [row.get(f"barrier_margin_law_min_rad_{j}") for j in (1, 2)]
    if all(isinstance(v, float) and math.isfinite(v) for v in law):
        return law
    return [row.get(f"barrier_margin_min_rad_{j}") for j in (1, 2)]


def margin_share(row) -> float:
    """min over joints of margin / k_b (1: never left the origin, <= 0: reached the barrier)."""
    k_b = _k_b(row["parameter_set"])
    m = margins(row)
    return min(m[j] / k_b[j] for j in range(2)) if all(isinstance(v, float) for v in m) else math.nan


def _cell(row) -> str:
    if row is None:
        return "-"
    if row["status"] != "ok":
        t = row.get("failure_time_s")
        return f"**fails** at {t:.3g} s" if isinstance(t, float) else f"**{row['status']}**"
    return f"{margin_share(row):.2f}"


def _pair(row, key, fmt="{:.3g}"):
    values = [row.get(f"{key}_{j}") for j in (1, 2)]
    if not all(isinstance(v, float) and math.isfinite(v) for v in values):
        return "-"
    return " / ".join(fmt.format(v) for v in values)


def _ms(h) -> str:
    return f"{h * 1e3:g} ms"


def headline(rows, configurations, couplings, step_sizes) -> list[str]:
    """One line per configuration: the step sizes it completes at, per coupling."""
    lines = []
    by = {(r["configuration"], r["coupling"], r["step_size"]): r for r in rows}
    for key in configurations:
        parts = []
        for coupling in couplings:
            done = [h for h in step_sizes if (key, coupling, h) in by and by[(key, coupling, h)]["status"] == "ok"]
            ran = [h for h in step_sizes if (key, coupling, h) in by]
            if not ran:
                continue
            fails = [by[(key, coupling, h)] for h in ran if by[(key, coupling, h)]["status"] != "ok"]
            first = min(fails, key=lambda r: r["step_size"]) if fails else None
            text = (f"{coupling}: completes at " + (", ".join(_ms(h) for h in done) if done else "no step size"))
            if first is not None and isinstance(first.get("failure_time_s"), float):
                text += f" (at {_ms(first['step_size'])} it fails at t = {first['failure_time_s']:.3g} s)"
            parts.append(text)
        if parts:
            lines.append(f"{CONFIGURATIONS[key][0]}: " + "; ".join(parts))
    return lines


def write_figure(rows, configurations, couplings, step_sizes, path: Path, inputs=()) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    by = {(r["configuration"], r["coupling"], r["step_size"]): r for r in rows}
    keys = [k for k in configurations if any(c == k for c, _, _ in by)]
    fig = Figure(figsize=(4.2 * len(couplings) + 2.6, 0.55 * len(keys) + 1.8))
    FigureCanvasAgg(fig)
    cmap = ListedColormap(np.vstack([np.array([[0.55, 0.1, 0.1, 1.0]]),
                                     __import__("matplotlib").colormaps["viridis"](np.linspace(0.05, 1.0, 255))]))
    image = None
    for p, coupling in enumerate(couplings):
        ax = fig.add_subplot(1, len(couplings), p + 1)
        grid = np.full((len(keys), len(step_sizes)), np.nan)
        for i, key in enumerate(keys):
            for j, h in enumerate(step_sizes):
                row = by.get((key, coupling, h))
                if row is None:
                    continue
                grid[i, j] = margin_share(row) if row["status"] == "ok" else -0.01
                text = (f"{margin_share(row):.2f}" if row["status"] == "ok" else
                        (f"fails\n{row['failure_time_s']:.2g} s" if isinstance(row.get("failure_time_s"), float)
                         else row["status"]))
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        color="white" if row["status"] != "ok" or margin_share(row) < 0.5 else "black")
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=-0.01, vmax=1.0, aspect="auto")
        ax.set_xticks(range(len(step_sizes)), [f"{h * 1e3:g}" for h in step_sizes])
        ax.set_xlabel("communication step h [ms]")
        ax.set_yticks(range(len(keys)), [CONFIGURATIONS[k][0] for k in keys] if p == 0 else [""] * len(keys),
                      fontsize=8)
        ax.set_title(f"{coupling} coupling" + (" (one-step delay, = libcosim)" if coupling == "jacobi" else ""),
                     fontsize=10)
    if image is not None:
        bar = fig.colorbar(image, ax=fig.axes, shrink=0.8)
        bar.set_label("barrier margin min_t (k_b - |f1|) / k_b, worse joint (dark red: failed)", fontsize=8)
    fig.suptitle("Robustness map: 20 s on the paper's reference (shaped where the row says)", fontsize=11)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path, inputs, "study figure") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    return path


#: the importers whose own masters (and clocks) the report runs each configuration in, at 1 ms
IMPORTER_CLOCKS = ("fmpy", "ecos")
IMPORTER_STEP = 1e-3


def importer_cells(build_dir: Path, configurations, importers=IMPORTER_CLOCKS, stop: float = 20.0,
                   h: float = IMPORTER_STEP, log=lambda _m: None) -> dict:
    """{(configuration, importer): interop cell} (ftlm.studies.interop_matrix.run_cell): each
    configuration without single-value overrides (an importer is given a parameter set, not
    values) in each importer's own master, on the native twin of its SSP where it is built (the
    same floats as the pythonfmu one, in a fraction of the time)."""
    from . import interop_matrix as im

    cells = {}
    for key in configurations:
        _label, stem, parameter_set, overrides = CONFIGURATIONS[key]
        if overrides:
            continue
        native = Path(build_dir) / f"{stem}_native.ssp"
        ssp = native if native.is_file() else Path(build_dir) / f"{stem}.ssp"
        for importer in importers:
            log(f"{key} in {importer} ({ssp.name}, {h * 1e3:g} ms)")
            cells[(key, importer)] = im.run_cell(importer, ssp, parameter_set, DEFAULTS, stop=stop, h=h)
    return cells


def importer_outcome(cell, h: float, stop: float) -> str:
    """"completes", or where the importer's run stopped (markdown)."""
    if cell is None:
        return "-"
    t = cell.get("time")
    end = (cell.get("end") or {}).values()
    if cell["status"] == "completes":
        if isinstance(t, float) and t >= stop - 0.5 * h and all(math.isfinite(v) for v in end):
            return "completes"
        # an importer that steps on past a refused step (Ecos) ends early or with a non-finite
        # state: a failure, whatever the cell's status says
        return f"**fails**: state not finite by t = {t:.4g} s" if isinstance(t, float) else "**fails**"
    return f"**fails** at {t:.4g} s" if isinstance(t, float) and t > 0 else f"**{cell['status']}**"


def _importer_section(cells: dict, configurations, importers, h: float, stop: float) -> list[str]:
    if not cells:
        return []
    text = lambda cell: importer_outcome(cell, h, stop)

    md = [f"## In the importers' own masters ({_ms(h)})", "",
          "The map above is our master; another importer steps the same SSP with its own clock and",
          "initialization. fmpy's simulate_ssp adds its time up in floats (t + h + h ...), so the reference",
          "it samples rounds differently from k h, and a loop near its limit fails elsewhere or not at",
          "all. Each configuration without single-value overrides (an importer takes a parameter set), run",
          "as `ftlm study interop` runs a cell (ftlm/studies/interop_matrix.py: no set named for the",
          "default; on the native twin of the SSP where built, the same floats); the Jacobi column of the",
          "map is ours and libcosim's (bit for bit).", "",
          "| configuration | ours, jacobi (map) | " + " | ".join(importers) + " |",
          "|---|---|" + "---|" * len(importers)]
    for key in configurations:
        if not any((key, i) in cells for i in importers):
            continue
        md.append(f"| {CONFIGURATIONS[key][0]} | {{jacobi:{key}}} | "
                  + " | ".join(text(cells.get((key, i))) for i in importers) + " |")
    return md + [""]


def write_report(rows, spec, configurations, couplings, step_sizes, missing: dict, report: Path,
                 command: str, cells: dict | None = None, importers=IMPORTER_CLOCKS) -> dict:
    report = Path(report)
    inputs = list(spec.ssps)
    figure = write_figure(rows, configurations, couplings, step_sizes,
                          report.parent / "figures" / "robustness_margin.png", inputs)
    by = {(r["configuration"], r["coupling"], r["step_size"]): r for r in rows}
    keys = [k for k in configurations if k not in missing]
    lines_head = headline(rows, keys, couplings, step_sizes)
    md = [
        "# Robustness map: coupling and step size",
        "",
        f"Generated by `{command}` ({len(rows)} runs of {spec.stop_time:g} s on the paper's reference,",
        "15 / 10 deg square waves, 10 s period, input-shaped where the configuration says so; results in `"
        + spec.output.as_posix() + "/runs.csv`).",
        "Do not edit by hand: rerun the command.",
        "",
        "The paper proves its law in continuous time; a co-simulation samples it. Each configuration",
        f"runs on its SSP (`{'`, `'.join(p.name for p in spec.ssps)}`) through the master under both couplings: "
        "Gauss-Seidel",
        "(`ftlm run`'s default: the torque at t_k from the plant's outputs at t_k) and Jacobi",
        "(`--coupling jacobi`: outputs exchanged after the step, the controller sees the plant one step late;",
        "bit-identical to libcosim, and to fmpy's simulate_ssp up to its clock's rounding, see",
        "[interop.md](interop.md)). The `rig:` rows carry the virtual rig's sensor models (encoder",
        "quantisation, strain-gauge noise, velocity filters, torque limits: parameter sets `virtual-rig`,",
        "`tuned-virtual-rig`).",
        "",
        "Per run: **completed** or the time of the refused step (the controller's barrier guard, or a",
        "state that became non-finite); **margin** = min over the run of k_b_i - |f1_i| with the law's own",
        "f1 (the composite error for the variant; for PSF, which has no barrier, the hub error against the",
        "set's k_b), in the matrices as a share of k_b for the worse joint; **ss error** = steady-state",
        "tracking error and **vibration** = link-deflection RMS (ftlm_analysis/metrics.py), on the plant's",
        "true state.",
        "",
        "## Headline",
        "",
    ]
    for key in keys:   # the headline also names where the importers' own masters complete
        outcomes = [f"{imp}: {importer_outcome(cells[(key, imp)], IMPORTER_STEP, spec.stop_time).replace('**', '')}"
                    for imp in importers if (key, imp) in (cells or {})]
        for i, line in enumerate(lines_head):
            if outcomes and line.startswith(f"{CONFIGURATIONS[key][0]}: "):
                lines_head[i] += f"; in their own masters at {_ms(IMPORTER_STEP)}: " + ", ".join(outcomes)
    md += [f"* {line}" for line in lines_head]
    for key, why in missing.items():
        md.append(f"* {CONFIGURATIONS[key][0]}: not run ({why}).")
    sentence = abruptness(rows)
    if sentence:
        md += ["", sentence]
    md += ["", "![robustness map](figures/robustness_margin.png)", ""]
    clock_lines = _importer_section(cells or {}, keys, importers, IMPORTER_STEP, spec.stop_time)
    for i, line in enumerate(clock_lines):   # the map's own Jacobi cell at the importers' step
        for key in keys:
            line = line.replace(f"{{jacobi:{key}}}", _cell(by.get((key, "jacobi", IMPORTER_STEP))))
        clock_lines[i] = line
    md += clock_lines
    for coupling in couplings:
        md += [f"## Margin share, {coupling} coupling", "",
               "| configuration | " + " | ".join(_ms(h) for h in step_sizes) + " |",
               "|---|" + "---|" * len(step_sizes)]
        for key in keys:
            md.append(f"| {CONFIGURATIONS[key][0]} | "
                      + " | ".join(_cell(by.get((key, coupling, h))) for h in step_sizes) + " |")
        md.append("")
    md += ["## Every run", "",
           "Values joint 1 / joint 2.", "",
           "| configuration | coupling | h | completed | margin [rad] | ss error [deg] | vibration RMS [deg] "
           "| peak torque [N m] |",
           "|---|---|---|---|---|---|---|---|"]
    for key in keys:
        for coupling in couplings:
            for h in step_sizes:
                row = by.get((key, coupling, h))
                if row is None:
                    continue
                if row["status"] == "ok":
                    done = "yes"
                    m = margins(row)
                    margin = f"{m[0]:.3g} / {m[1]:.3g}"
                else:
                    t = row.get("failure_time_s")
                    done = f"no: fails at t = {t:.4g} s" if isinstance(t, float) else f"no ({row['status']})"
                    margin = "< 0 (barrier)" if "barrier" in (row.get("error") or "") else "-"
                md.append(f"| {CONFIGURATIONS[key][0]} | {coupling} | {_ms(h)} | {done} | {margin} | "
                          f"{_pair(row, 'tracking_error_steady_state_deg')} | {_pair(row, 'vibration_rms_deg')} | "
                          f"{_pair(row, 'torque_peak_Nm')} |")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        reasons: dict[str, int] = {}
        for r in failed:
            error = r.get("error") or ""
            joint = re.search(r"barrier violated on joint (\d)", error)
            why = f"the barrier on joint {joint.group(1)}" if joint else (error.split(": ", 1)[-1][:100] or r["status"])
            reasons[why] = reasons.get(why, 0) + 1
        md += ["", "Why runs stopped: " + "; ".join(f"{why} ({n} of {len(failed)})" for why, n in reasons.items())
               + " (each run's logged reason: the `error` column of runs.csv)."]
    write_text(report, "\n".join(md) + "\n", inputs, "study report")
    return {"report": report, "figure": figure, "headline": lines_head}


def abruptness(rows) -> str | None:
    """One sentence: how close the completed fixed-time runs came to the barrier, and how early
    the failed ones failed (the margin is no early warning when the sampled loop is unstable)."""
    fixed_time = [r for r in rows if CONFIGURATIONS.get(r["configuration"], ("", ""))[1] == "FTLM"]
    done = [margin_share(r) for r in fixed_time if r["status"] == "ok" and math.isfinite(margin_share(r))]
    failed = [r.get("failure_time_s") for r in fixed_time if r["status"] != "ok"]
    failed = [t for t in failed if isinstance(t, float)]
    if not done or not failed:
        return None
    early = sum(t < 1.0 for t in failed)
    return (f"Every completed fixed-time run kept at least {min(done):.2f} of k_b (worse joint) between its "
            f"error and the barrier, and {early} of the {len(failed)} failed ones crossed it within the first "
            f"second (the last at t = {max(failed):.3g} s): where the sampled loop is unstable the margin gives "
            "no warning, it goes from large to crossed.")


# -- command line ----------------------------------------------------------------------------------
def add_arguments(p, positional: bool = True) -> None:
    if positional:
        p.add_argument("study", choices=["robustness"], help="robustness: the map of docs/robustness.md")
    p.add_argument("--build-dir", type=Path, default=Path("build"),
                   help="where FTLM.ssp and FTLM_PSF.ssp are (built there if missing)")
    p.add_argument("--output", type=Path, default=Path("results/robustness"), help="sweep results folder")
    p.add_argument("--report", type=Path, default=None,
                   help="the report (default OUTPUT/robustness.md; docs/robustness.md regenerates the document)")
    p.add_argument("--stop-time", type=float, default=20.0)
    p.add_argument("--configurations", nargs="+", default=list(CONFIGURATIONS), metavar="KEY",
                   help="default: all of " + ", ".join(CONFIGURATIONS))
    p.add_argument("--couplings", nargs="+", default=list(COUPLINGS), choices=COUPLINGS)
    p.add_argument("--step-sizes", nargs="+", type=float, default=list(STEP_SIZES), metavar="H")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default and most: the cores this process may use)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster")
    p.add_argument("--timeout", type=float, default=None, help="seconds per run")
    p.add_argument("--importers", nargs="*", default=list(IMPORTER_CLOCKS), choices=["fmpy", "ecos", "libcosim",
                                                                                  "cofmupy"],
                   help="also run each configuration (without overrides) in these importers' own masters at 1 ms "
                        "(default: fmpy ecos; none: --importers with no name)")
    p.add_argument("--quiet", action="store_true")


def run(args) -> int:
    from ftlm_batch.sweep import run_sweep

    def say(text):
        if not args.quiet:
            print(f"ftlm study: {text}", flush=True)

    from ftlm_io.atomic import check_folder, check_target
    from ftlm_io.options import check_numbers

    # every number and every target before any work: a bad one costs no run
    from ftlm_batch.sweep import RECORDED_COLUMNS

    check_numbers(start_time=0.0, stop_time=args.stop_time, step_sizes=args.step_sizes, workers=args.workers,
                  timeout=args.timeout, values_per_step=RECORDED_COLUMNS, output_format="memory", force=None)
    ssps = map_ssps(args.build_dir)
    report_path = args.report or args.output / "robustness.md"
    # every SSP of the build folder is an input, not only the ones the map runs: the importer cells
    # and a rebuild read the others, and a report written over one would break them
    build = Path(args.build_dir)
    canonical = [build / f"{stem}.ssp" for stem in ("FTLM", "FTLM_PSF", "FTLM_native", "FTLM_PSF_native")]
    inputs = sorted({*ssps, *canonical, *build.glob("*.ssp")}) + [build]
    check_folder(args.output, inputs, "study results")
    check_target(report_path, inputs, "study report")
    check_target(report_path.parent / "figures" / "robustness_margin.png", inputs, "study figure")
    if not all(p.is_file() for p in ssps):
        from ..build import build_all

        say(f"building FMUs and SSPs into {args.build_dir}")
        build_all(args.build_dir)
    spec = robustness_spec(args.build_dir, args.output, args.stop_time)
    step_sizes = [float(h) for h in args.step_sizes]
    runs, missing = robustness_runs(spec, args.configurations, args.couplings, step_sizes)
    if not runs:
        raise FtlmError("study robustness: no configuration to run (" + "; ".join(missing.values()) + ")")
    extra_keys = sorted({k for r in runs for k in r.overrides})
    report = run_sweep(spec, runs, workers=args.workers, scheduler=args.scheduler, timeout=args.timeout,
                       quiet=args.quiet, parameter_sets=known_sets(), extra_keys=extra_keys)
    say(str(report))
    command = "ftlm study robustness" + ("" if args.report is None else f" --report {args.report.as_posix()}")
    if args.stop_time != 20.0:
        command += f" --stop-time {args.stop_time:g}"
    importers = list(args.importers)
    cells = importer_cells(args.build_dir, [k for k in args.configurations if k not in missing], importers,
                           args.stop_time, log=say) if importers else {}
    if importers != list(IMPORTER_CLOCKS):
        command += " --importers" + "".join(f" {i}" for i in importers)
    out = write_report(report.rows, spec, [k for k in args.configurations], args.couplings, step_sizes, missing,
                       report_path, command, cells, importers)
    for line in out["headline"]:
        say(line)
    say(f"wrote {out['report']}, {out['figure']}, {report.summary_path}")
    return 0
