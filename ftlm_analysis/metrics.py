"""Performance metrics of one closed-loop run, as compared in the paper.

Every metric is per joint (tracking, torque) or per link (vibration) and
returned as ``[joint 1, joint 2]``. Angles are reported in degrees.

Definitions (the paper names its indicators but does not define them; these
are ours, applied identically to every controller):

``tracking error``
    e_i(t) = theta_i(t) - theta_ref_i(t).
``transition``
    an instant where the reference starts to move: a sample where
    |dtheta_ref_i| becomes non-zero after a sample where it was zero (and
    t = 0). Found from the recorded reference, so any waveform works.
``steady-state window``
    the last ``window`` seconds (default 2 s) before each transition after
    the first, and before the end of the run; where a plateau is shorter than
    the window, the whole plateau after the reference came to rest.
``*_max``
    max_t |x(t)| over the whole run.
``*_peak_to_peak``
    max_t x(t) - min_t x(t) over the whole run.
``*_steady_state``
    max |x(t)| over the union of the steady-state windows: the worst residual
    once the reference has been at rest for a while.
``vibration_rms``
    the RMS of alpha_i over each half-period (the interval between two
    transitions), averaged over half-periods.
``vibration_settling_time``
    after each transition, the time until |alpha_i| stays within
    ``vibration_band_deg`` (default 0.1 deg) until the next transition;
    the maximum over transitions. If it never settles in some interval, the
    whole interval's length counts (and the value is flagged by being equal
    to the interval length).
``tracking_settling_time``
    the same with |e_i| and ``tracking_band_deg`` (default 0.5 deg).
``torque_peak``, ``torque_rms``
    max_t |tau_i| and the RMS of tau_i over the run (commanded torque).
``control_energy``
    integral of tau_i(t)^2 dt over the run [N^2 m^2 s] (trapezoidal rule).
``barrier_margin_min``
    min_t (k_b_i - |e_i(t)|) in rad: negative means the error left the
    barrier region |f1| < k_b.
"""
from __future__ import annotations

import math

import numpy as np

DEG = 180.0 / math.pi


def transitions(time: np.ndarray, reference_velocity: np.ndarray) -> list[int]:
    """Sample indices where the reference starts to move (t = 0 included)."""
    moving = np.abs(reference_velocity) > 0.0
    starts = np.flatnonzero(moving[1:] & ~moving[:-1]) + 1
    return sorted({0, *starts.tolist()})


def _rest_start(moving: np.ndarray, begin: int, end: int) -> int:
    """First index in [begin, end) from which the reference stays at rest."""
    segment = moving[begin:end]
    if not segment.any():
        return begin
    return begin + int(np.flatnonzero(segment)[-1]) + 1


def steady_state_mask(time, reference_velocity, window: float = 2.0) -> np.ndarray:
    """Boolean mask of the steady-state windows (see module docstring)."""
    time = np.asarray(time, dtype=float)
    moving = np.abs(np.asarray(reference_velocity)) > 0.0
    bounds = transitions(time, reference_velocity)[1:] + [len(time)]
    mask = np.zeros(len(time), dtype=bool)
    begin = 0
    for end in bounds:
        rest = _rest_start(moving, begin, end)
        if rest < end:
            at_rest = np.arange(rest, end)
            mask[at_rest[time[at_rest] >= time[end - 1] - window]] = True
        begin = end
    return mask


def _intervals(time, reference_velocity):
    starts = transitions(time, reference_velocity)
    return list(zip(starts, starts[1:] + [len(time)]))


def settling_time(time, signal, reference_velocity, band: float) -> float:
    """Max over transitions of the time until |signal| stays within ``band``."""
    time = np.asarray(time, dtype=float)
    outside = np.abs(np.asarray(signal, dtype=float)) > band
    worst = 0.0
    for begin, end in _intervals(time, reference_velocity):
        excursions = np.flatnonzero(outside[begin:end])
        if excursions.size == 0:
            continue
        # Settled from the sample after the last excursion (or never, within
        # this interval: then the interval's length counts).
        settled_index = min(begin + int(excursions[-1]) + 1, end - 1)
        worst = max(worst, float(time[settled_index] - time[begin]))
    return worst


def half_period_rms(time, signal, reference_velocity) -> float:
    """Mean over the intervals between transitions of the RMS of ``signal``."""
    signal = np.asarray(signal, dtype=float)
    values = [
        float(np.sqrt(np.mean(signal[begin:end] ** 2)))
        for begin, end in _intervals(time, reference_velocity)
        if end > begin
    ]
    return float(np.mean(values)) if values else 0.0


def run_metrics(
    time,
    theta,
    theta_ref,
    dtheta_ref,
    alpha,
    tau,
    k_b,
    window: float = 2.0,
    vibration_band_deg: float = 0.1,
    tracking_band_deg: float = 0.5,
) -> dict[str, list[float]]:
    """All metrics of one run. Arrays are shaped (2, n_samples) in SI units."""
    time = np.asarray(time, dtype=float)
    theta, theta_ref, dtheta_ref, alpha, tau = (
        np.asarray(a, dtype=float) for a in (theta, theta_ref, dtheta_ref, alpha, tau)
    )
    error = theta - theta_ref
    result: dict[str, list[float]] = {key: [] for key in KEYS}
    for j in range(2):
        steady = steady_state_mask(time, dtheta_ref[j], window)
        e_deg, a_deg = error[j] * DEG, alpha[j] * DEG
        result["tracking_error_max_deg"].append(float(np.max(np.abs(e_deg))))
        result["tracking_error_peak_to_peak_deg"].append(float(np.ptp(e_deg)))
        result["tracking_error_steady_state_deg"].append(
            float(np.max(np.abs(e_deg[steady]))) if steady.any() else math.nan
        )
        result["vibration_max_deg"].append(float(np.max(np.abs(a_deg))))
        result["vibration_peak_to_peak_deg"].append(float(np.ptp(a_deg)))
        result["vibration_steady_state_deg"].append(
            float(np.max(np.abs(a_deg[steady]))) if steady.any() else math.nan
        )
        result["vibration_rms_deg"].append(half_period_rms(time, a_deg, dtheta_ref[j]))
        result["vibration_settling_time_s"].append(
            settling_time(time, a_deg, dtheta_ref[j], vibration_band_deg)
        )
        result["tracking_settling_time_s"].append(
            settling_time(time, e_deg, dtheta_ref[j], tracking_band_deg)
        )
        result["torque_peak_Nm"].append(float(np.max(np.abs(tau[j]))))
        result["torque_rms_Nm"].append(float(np.sqrt(np.mean(tau[j] ** 2))))
        result["control_energy"].append(float(np.trapezoid(tau[j] ** 2, time)))
        result["barrier_margin_min_rad"].append(float(np.min(k_b[j] - np.abs(error[j]))))
    return result


KEYS = (
    "tracking_error_max_deg",
    "tracking_error_peak_to_peak_deg",
    "tracking_error_steady_state_deg",
    "vibration_max_deg",
    "vibration_peak_to_peak_deg",
    "vibration_steady_state_deg",
    "vibration_rms_deg",
    "vibration_settling_time_s",
    "tracking_settling_time_s",
    "torque_peak_Nm",
    "torque_rms_Nm",
    "control_energy",
    "barrier_margin_min_rad",
)
