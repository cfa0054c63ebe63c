"""The paper's claims as one list, scored the same way for every pair of runs.

A claim compares a controller C with a baseline B on one metric (ftlm_analysis.metrics), per
joint; it does not care which laws produced the two runs. ``PAPER_CLAIMS`` is what the paper
says the fixed-time law does better than PSF:

* Section 4.2: max tracking error lower, max vibration lower (per link);
* Table 2: tracking error peak-to-peak lower, steady-state tracking error lower, steady-state
  vibration lower (the band the vibration "eventually converges within", Section 5.3) and
  steady-state vibration peak-to-peak lower ("the peak-to-peak value of steady-state
  vibration", Section 5.3: max - min within the steady-state windows, not over the run);
* Section 4.2 "comparable peak input": peak torque <= 1.25 x the baseline's;
* Section 4.2 "the tracking errors remain within the prescribed boundaries": the hub error
  inside k_b at every step.

Outcome of a comparative claim, per joint, with d the metric's resolution floor
(metrics.resolution_floors): ``win`` if C < B - d, ``loss`` if C > B + d, else ``tie`` (no
sensor of the rig could tell the two apart: the claim is neither reproduced nor refuted). A
steady-state claim is evaluated in every window of metrics.WINDOWS_S (the paper does not say
how long its steady state is); summarised over the windows it is a win only if it wins in every
window, a loss if it loses in any, else a tie. A bound (``ratio<=`` with bound >= 1,
``margin>0``) is ``met`` or ``missed``. Where neither run has a value (a steady state on a
reference that never rests, e.g. a sine) the row is ``n/a``, counted apart. A comparison may add rows (``extra``), never drop one.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .metrics import LOSS, STEADY_STATE_BASES, TIE, WIN, WINDOWS_S, floor_of, outcome, resolution_floors, window_key

MET, MISSED = "met", "missed"
NOT_APPLICABLE = "n/a"   # neither run has the metric (a steady state on a reference that never rests)


class Claim(NamedTuple):
    text: str
    key: str          # metrics key (a steady-state base key: evaluated per window)
    kind: str         # "lower" | "ratio<=" | "margin>0"
    bound: float | None = None
    source: str = ""  # where the paper states it


PAPER_CLAIMS = (
    Claim("max tracking error lower", "tracking_error_max_deg", "lower", None, "Sec. 4.2; Table 2"),
    Claim("max vibration lower", "vibration_max_deg", "lower", None, "Sec. 4.2"),
    Claim("tracking error peak-to-peak lower", "tracking_error_peak_to_peak_deg", "lower", None, "Table 2"),
    Claim("steady-state tracking error lower", "tracking_error_steady_state_deg", "lower", None,
          "Table 2; Sec. 4.2"),
    Claim("steady-state vibration lower", "vibration_steady_state_deg", "lower", None, "Table 2"),
    Claim("steady-state vibration peak-to-peak lower", "vibration_steady_state_peak_to_peak_deg", "lower", None,
          "Table 2"),
    Claim("peak torque <= 1.25 x", "torque_peak_Nm", "ratio<=", 1.25, "Sec. 4.2 (comparable peak input)"),
    Claim("abs(theta - theta_d) < k_b at every step (hub error)", "barrier_margin_min_rad", "margin>0", 0.0,
          "Sec. 4.2"),
)


def as_claims(rows) -> tuple[Claim, ...]:
    """Claims from (text, key, kind, bound[, source]) tuples."""
    return tuple(r if isinstance(r, Claim) else Claim(*r) for r in rows)


def evaluate(claims, metrics: dict, controller: str, baseline: str, floors: dict | None = None) -> list[dict]:
    """One entry per claim, and per window for a steady-state key: both runs' values, ratio,
    floor, outcome (win / tie / loss), ``verdict`` per joint (the outcome; ``met`` / ``missed``
    for a bound) and ``holds`` (a win, or the bound met). A claim whose metric the controller's
    run lacks (the law's own f1 on a law without one) is left out."""
    floors = floors if floors is not None else resolution_floors()
    out = []
    for claim in as_claims(claims):
        text, key, kind, bound = claim.text, claim.key, claim.kind, claim.bound
        keys = [(window_key(key, w), w) for w in WINDOWS_S] if key in STEADY_STATE_BASES else [(key, None)]
        for k, window in keys:
            ours = metrics[controller].get(k)
            if ours is None:
                continue
            entry = {"target": text, "source": claim.source, "metric": k, "kind": kind, "bound": bound,
                     "window_s": window, "controller": controller, "baseline": baseline, "values": list(ours)}
            if kind == "margin>0":
                entry["holds"] = [v > bound for v in ours]
                entry["verdict"] = [MET if h else MISSED for h in entry["holds"]]
                out.append(_finite(entry))
                continue
            theirs = metrics[baseline][k]
            joint_floors = [floor_of(k, floors, j) for j in range(2)]
            if not any(_finite_number(v) for v in (*ours, *theirs)):
                entry.update(baseline_values=list(theirs), ratio=[math.nan] * 2, floor=joint_floors,
                             outcome=[NOT_APPLICABLE] * 2, holds=[False, False], verdict=[NOT_APPLICABLE] * 2)
                out.append(_finite(entry))
                continue
            results = [outcome(ours[j], theirs[j], joint_floors[j]) for j in range(2)]
            ratios = [ours[j] / theirs[j] if theirs[j] else math.inf for j in range(2)]
            if kind == "lower":
                holds = [r == WIN for r in results]
                verdict = list(results)
            elif kind == "ratio<=":
                if bound < 1.0:   # "X % lower": a win by at least that much
                    holds = [ratios[j] <= bound and results[j] == WIN for j in range(2)]
                    verdict = [WIN if holds[j] else (TIE if results[j] == TIE else LOSS) for j in range(2)]
                else:             # "no higher", "<= 1.25 x": a bound, also met by a tie
                    holds = [ratios[j] <= bound or results[j] == TIE for j in range(2)]
                    verdict = [MET if h else MISSED for h in holds]
            else:
                raise ValueError(f"claim {text!r}: unknown kind {kind!r}")
            entry.update(baseline_values=list(theirs), ratio=ratios, floor=joint_floors, outcome=results,
                         holds=holds, verdict=verdict)
            out.append(_finite(entry))
    return out


def summarise(entries: list[dict]) -> list[dict]:
    """One row per claim (windows folded: module doc): ``{"target", "source", "kind", "verdict":
    [joint 1, joint 2], "windows": {window: verdict}}``, in the entries' order."""
    rows: dict[str, dict] = {}
    for e in entries:
        row = rows.setdefault(e["target"], {"target": e["target"], "source": e.get("source", ""),
                                            "kind": e["kind"], "per_window": []})
        row["per_window"].append(e["verdict"])
    for row in rows.values():
        row["verdict"] = [_fold([v[j] for v in row["per_window"]]) for j in range(2)]
        del row["per_window"]
    return list(rows.values())


def _finite_number(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def _fold(verdicts: list[str]) -> str:
    verdicts = [v for v in verdicts if v != NOT_APPLICABLE] or [NOT_APPLICABLE]
    if verdicts == [NOT_APPLICABLE]:
        return NOT_APPLICABLE
    if all(v in (MET, MISSED) for v in verdicts):
        return MET if all(v == MET for v in verdicts) else MISSED
    if all(v == WIN for v in verdicts):
        return WIN
    return LOSS if LOSS in verdicts else TIE


def count(rows: list[dict]) -> dict[str, int]:
    """Per-joint cells of the summary rows: how many wins, ties, losses (comparative claims) and
    bounds met / missed. A tie is counted as a tie, never as a win."""
    counts = {WIN: 0, TIE: 0, LOSS: 0, MET: 0, MISSED: 0, NOT_APPLICABLE: 0}
    for row in rows:
        for v in row["verdict"]:
            counts[v] += 1
    return counts


def headline(rows: list[dict]) -> str:
    c = count(rows)
    na = f", {c[NOT_APPLICABLE]} not applicable" if c[NOT_APPLICABLE] else ""
    return (f"{c[WIN]} wins, {c[TIE]} ties (within the resolution floor), {c[LOSS]} losses{na}; "
            f"bounds {c[MET]} met, {c[MISSED]} missed (per joint)")


def _finite(entry: dict) -> dict:
    """JSON has no inf / NaN: 1e300 for an infinite ratio, None for NaN."""
    for name in ("values", "baseline_values", "ratio"):
        if name in entry:
            entry[name] = [None if isinstance(v, float) and math.isnan(v)
                           else (math.copysign(1e300, v) if isinstance(v, float) and math.isinf(v) else v)
                           for v in entry[name]]
    return entry
