"""Metric tables of docs/reproduction.md, rendered from the compare record
(docs/generated/compare.json, written by ``python -m ftlm.studies.doc_sections --run compare``).

Each function takes the whole record and returns one section's markdown; every number in it is
a recorded metric (or a ratio of two), or one the paper reports (ftlm.paper), never typed in.
"""
from __future__ import annotations

import math

from ftlm import paper

SS = "_steady_state_2s_deg"   # the Table 2 columns show the 2 s window (docs/reproduction.md)


def _number(v) -> str:
    if v is None or not math.isfinite(v):   # the record keeps NaN as None
        return "-"
    return f"{v:.3g}"


def _pair(values) -> str:
    return " / ".join(_number(v) for v in values)


def _metric(record: dict, scenario: str, run: str, key: str) -> list:
    return record[scenario]["runs"][run]["metrics"][key]


def _ratio_cell(record: dict, scenario: str, run: str, baseline: str, key: str) -> str:
    """FT / baseline per joint, ``tie`` where the difference is within the resolution floor
    (ftlm_analysis.metrics.outcome, the claims' rule)."""
    from ftlm_analysis.metrics import TIE, floor_of, outcome

    ours, theirs = _metric(record, scenario, run, key), _metric(record, scenario, baseline, key)
    floors = record[scenario]["floors"]
    cells = []
    for j in range(2):
        a, b = ours[j], theirs[j]
        if a is None or b is None:
            cells.append("-")
        elif outcome(a, b, floor_of(key, floors, j)) == TIE:
            cells.append("tie")
        else:
            cells.append(f"{a / b:.3g}" if b else "inf")
    return " / ".join(cells)


METRIC_ROWS = (
    ("max tracking error [deg]", "tracking_error_max_deg"),
    ("steady-state error, 2 s [deg]", "tracking_error" + SS),
    ("steady-state error, 4 s [deg]", "tracking_error_steady_state_4s_deg"),
    ("max vibration [deg]", "vibration_max_deg"),
    ("vibration RMS [deg]", "vibration_rms_deg"),
    ("steady-state vibration, 2 s [deg]", "vibration" + SS),
    ("vibration settling time [s]", "vibration_settling_time_s"),
    ("peak torque [N m]", "torque_peak_Nm"),
)


def metric_table(record: dict, scenario: str, columns, rows=METRIC_ROWS) -> str:
    """Rows: metrics; columns: ``(header, run)`` of one scenario; link 1 / link 2."""
    lines = [f"`ftlm compare --scenario {scenario}`, link 1 / link 2 (vibration settling: the worst edge's time "
             "until the link stays within 0.1 deg; the whole interval between edges if it never does):", "",
             "| metric | " + " | ".join(h for h, _ in columns) + " |", "|---|" + "---|" * len(columns)]
    for label, key in rows:
        lines.append(f"| {label} | " + " | ".join(_pair(_metric(record, scenario, run, key)) for _, run in columns)
                     + " |")
    return "\n".join(lines) + "\n"


VARIANT_COLUMNS = (("PSF", "psf"), ("FT as written", "fixed_time_as_written"),
                   ("FT + feedback", "fixed_time"), ("PSF + the same feedback", "psf_feedback"))


def variant_simulation(record: dict) -> str:
    return metric_table(record, "paper-simulation", VARIANT_COLUMNS)


def variant_rig(record: dict) -> str:
    return metric_table(record, "virtual-rig", VARIANT_COLUMNS)


TABLE2_KEYS = ("tracking_error_peak_to_peak_deg", "tracking_error_max_deg", "tracking_error_steady_state_deg",
               "vibration_steady_state_peak_to_peak_deg", "vibration_steady_state_deg")


def table2(record: dict) -> str:
    """Table 2's layout: ours on the virtual rig (plain and shaped reference) beside the paper's."""
    from ftlm_analysis.metrics import STEADY_STATE_BASES, window_key

    recorded = lambda key: window_key(key, 2.0) if key in STEADY_STATE_BASES else key
    runs = (("PSF (ours)", "virtual-rig", "psf"), ("FT as written (ours)", "virtual-rig", "fixed_time_as_written"),
            ("FT + feedback, `tuned-virtual-rig` (ours)", "virtual-rig", "fixed_time"),
            ("PSF + the same feedback (ours)", "virtual-rig", "psf_feedback"),
            ("FT as written, shaped reference (ours, `virtual-rig-shaped`)", "virtual-rig-shaped",
             "fixed_time_as_written"),
            ("PSF, shaped reference (ours, `virtual-rig-shaped`)", "virtual-rig-shaped", "psf"))
    lines = ["`ftlm compare --scenario virtual-rig` and `--scenario virtual-rig-shaped` beside the paper's Table 2 "
             "(its columns as it defines them: vibration peak-to-peak and steady state are those of the "
             "steady-state vibration); steady state: the 2 s window (the other windows: \"The window table\"). "
             "Link 1 / link 2 [deg].", "",
             "| method | tracking p-p | tracking max | tracking ss | vibration ss p-p | vibration ss |",
             "|---|---|---|---|---|---|"]
    for label, scenario, run in runs:
        lines.append(f"| {label} | " + " | ".join(_pair(_metric(record, scenario, run, recorded(k)))
                                                 for k in TABLE2_KEYS) + " |")
    for label, run in (("PSF (paper)", "psf"), ("FT (paper)", "fixed_time")):
        lines.append(f"| {label} | " + " | ".join(" / ".join(f"{v:g}" for v in paper.EXPERIMENT[run][k])
                                                 for k in TABLE2_KEYS) + " |")
    return "\n".join(lines) + "\n"


WINDOW_COMPARISONS = (
    ("sim: FT + feedback vs PSF", "paper-simulation", "fixed_time", "psf"),
    ("sim: FT + feedback vs PSF + feedback", "paper-simulation", "fixed_time", "psf_feedback"),
    ("sim: FT as written vs PSF", "paper-simulation", "fixed_time_as_written", "psf"),
    ("sim, shaped: FT as written vs PSF", "shaped", "fixed_time_as_written", "psf"),
    ("rig: FT + feedback vs PSF", "virtual-rig", "fixed_time", "psf"),
    ("rig: FT + feedback vs PSF + feedback", "virtual-rig", "fixed_time", "psf_feedback"),
    ("rig, shaped: FT as written vs PSF", "virtual-rig-shaped", "fixed_time_as_written", "psf"),
)


def windows(record: dict) -> str:
    """Every steady-state window: ratio FT / baseline, ``tie`` within the floor."""
    from ftlm_analysis.metrics import WINDOWS_S, window_key

    lines = ["Ratio FT / baseline per steady-state window (`ftlm compare`, `metrics.json` "
             "`*_steady_state_<W>s_deg`), link 1 / link 2; `tie` where the difference is within the "
             "resolution floor. The tuned variants' targets: tracking <= 0.4, vibration <= 0.7 (rig).", ""]
    for what, base in (("tracking", "tracking_error_steady_state_deg"), ("vibration", "vibration_steady_state_deg")):
        lines += [f"| comparison | {what} " + " | ".join(f"{w:g} s" for w in WINDOWS_S) + " |",
                  "|---|" + "---|" * len(WINDOWS_S)]
        for label, scenario, run, baseline in WINDOW_COMPARISONS:
            lines.append(f"| {label} | " + " | ".join(_ratio_cell(record, scenario, run, baseline,
                                                                  window_key(base, w)) for w in WINDOWS_S) + " |")
        lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"


def decoupled(record: dict) -> str:
    """paper-decoupled beside the paper's Section 4.2 numbers."""
    s = "paper-decoupled"
    sim = paper.SIMULATION
    paper_cell = lambda run, key: " / ".join(f"{v:g}" for v in sim[run][key]) if key in sim[run] else "-"
    rows = (("max tracking error [deg]", "tracking_error_max_deg", "tracking_error_max_deg"),
            ("steady-state error, 2 s [deg]", "tracking_error" + SS, "tracking_error_steady_state_deg"),
            ("max vibration [deg]", "vibration_max_deg", "vibration_max_deg"),
            ("vibration RMS [deg]", "vibration_rms_deg", None),
            ("peak torque [N m]", "torque_peak_Nm", None))
    pair = lambda run, key: _pair(_metric(record, s, run, key))
    lines = [f"`ftlm compare --scenario {s}` beside the paper's Section 4.2 numbers (its steady state "
             "\"approximately 0.2\" and \"approach zero\"), link 1 / link 2:", "",
             "| metric | paper PSF | PSF | paper FT | FT as written | FT as written, shaped (PSF shaped) | "
             "FT + feedback (PSF + feedback) |", "|---|---|---|---|---|---|---|"]
    for label, key, paper_key in rows:
        lines.append(f"| {label} | {paper_cell('psf', paper_key) if paper_key else '-'} | {pair('psf', key)} | "
                     f"{paper_cell('fixed_time', paper_key) if paper_key else '-'} | "
                     f"{pair('fixed_time_as_written', key)} | {pair('fixed_time_as_written_shaped', key)} "
                     f"({pair('psf_shaped', key)}) | {pair('fixed_time', key)} ({pair('psf_feedback', key)}) |")
    return "\n".join(lines) + "\n"


def generalisation_ratios(record: dict) -> str:
    """The tuned variant against PSF on the reference it was tuned on and on a new one."""
    cases = (("sim, tuning reference", "paper-simulation"), ("sim, new reference", "generalisation"),
             ("rig, tuning reference", "virtual-rig"), ("rig, new reference", "virtual-rig-generalisation"))
    rows = (("max tracking error", "tracking_error_max_deg"), ("ss tracking, 2 s (target <= 0.4)", "tracking_error" + SS),
            ("vibration RMS", "vibration_rms_deg"), ("ss vibration, 2 s (target <= 0.7, rig)", "vibration" + SS),
            ("peak torque (claim <= 1.25)", "torque_peak_Nm"))
    lines = ["FT + feedback (the scenario's tuned set) / PSF, link 1 / link 2; `tie` within the resolution floor "
             "(`ftlm compare --scenario` paper-simulation, generalisation, virtual-rig, virtual-rig-generalisation):",
             "", "| ratio | " + " | ".join(c for c, _ in cases) + " |", "|---|" + "---|" * len(cases)]
    for label, key in rows:
        lines.append(f"| {label} | " + " | ".join(_ratio_cell(record, s, "fixed_time", "psf", key) for _, s in cases)
                     + " |")
    return "\n".join(lines) + "\n"


def claim_by_claim(record: dict, scenario: str, paper_numbers: dict, runs, comparisons) -> str:
    """One row per paper claim: the paper's PSF -> FT numbers, ours per run (the claim's metric;
    steady state: the 2 s window) and each comparison's verdict, link 1 / link 2."""
    from ftlm_analysis.claims import PAPER_CLAIMS
    from ftlm_analysis.metrics import STEADY_STATE_BASES, window_key

    from .doc_sections import LETTER, _scored

    listed = {(c["controller"], c["baseline"]): c for c in record[scenario]["comparisons"]}
    verdicts = []
    for controller, baseline in comparisons:
        summary = _scored(record[scenario], listed[(controller, baseline)])["summary"]
        verdicts.append({r["target"]: "/".join(LETTER[v] for v in r["verdict"]) for r in summary})
    pnum = lambda run, key: " / ".join(f"{v:g}" for v in paper_numbers[run][key]) if key in paper_numbers[run] \
        else "-"
    lines = [f"`ftlm compare --scenario {scenario}`: per claim of the paper (ftlm_analysis/claims.py), the paper's "
             "numbers, ours (link 1 / link 2; steady state: the 2 s window, the verdict folds all four) and the "
             "verdict (W win, T tie, L loss; bounds ok / MISSED).", "",
             "| claim | paper PSF -> FT | " + " | ".join(h for h, _ in runs) + " | "
             + " | ".join(f"`{c}` vs `{b}`" for c, b in comparisons) + " |",
             "|---|---|" + "---|" * (len(runs) + len(comparisons))]
    for claim in PAPER_CLAIMS:
        key = window_key(claim.key, 2.0) if claim.key in STEADY_STATE_BASES else claim.key
        unit = "min margin, rad" if claim.kind == "margin>0" else "N m" if key.endswith("_Nm") else "deg"
        stated = claim.key in paper_numbers["psf"]
        lines.append(f"| {claim.text} [{unit}] | "
                     + (f"{pnum('psf', claim.key)} -> {pnum('fixed_time', claim.key)}" if stated else "-") + " | "
                     + " | ".join(_pair(_metric(record, scenario, run, key)) for _, run in runs) + " | "
                     + " | ".join(v[claim.text] for v in verdicts) + " |")
    return "\n".join(lines) + "\n"


def claims_simulation(record: dict) -> str:
    return claim_by_claim(record, "paper-simulation", paper.SIMULATION, VARIANT_COLUMNS[:3],
                          (("fixed_time_as_written", "psf"), ("fixed_time", "psf")))


def claims_rig(record: dict) -> str:
    return claim_by_claim(record, "virtual-rig", paper.EXPERIMENT, VARIANT_COLUMNS[:3],
                          (("fixed_time_as_written", "psf"), ("fixed_time", "psf")))


def robust_shaped(record: dict) -> str:
    """The shipped set that survives every importer's coupling, against PSF on the same shaper."""
    return metric_table(record, "robust-shaped", (("FT + feedback, `robust-shaped`", "fixed_time"),
                                                  ("PSF, the same shaper", "psf_clamped_hub_shaper")),
                        METRIC_ROWS + (("min hub-error margin to k_b [rad]", "barrier_margin_min_rad"),))


#: (document, section name) -> renderer of the compare record
SECTIONS = {
    ("docs/reproduction.md", "variant-simulation"): variant_simulation,
    ("docs/reproduction.md", "variant-rig"): variant_rig,
    ("docs/reproduction.md", "table2"): table2,
    ("docs/reproduction.md", "windows"): windows,
    ("docs/reproduction.md", "decoupled"): decoupled,
    ("docs/reproduction.md", "generalisation-ratios"): generalisation_ratios,
    ("docs/reproduction.md", "claims-simulation"): claims_simulation,
    ("docs/reproduction.md", "claims-rig"): claims_rig,
    ("docs/ssp.md", "robust-shaped"): robust_shaped,
}
