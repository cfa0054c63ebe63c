"""Performance metrics of one closed-loop run, as compared in the paper.

Every metric is per joint (tracking, torque) or per link (vibration) and
returned as ``[joint 1, joint 2]``. Angles are reported in degrees.

Definitions (the paper names its indicators but does not define them; these
are ours, applied identically to every controller):

``tracking error``
    e_i(t) = theta_i(t) - theta_ref_i(t).
``at rest``
    the reference is at rest where |dtheta_ref_i| <= ``rest_fraction`` (default
    1e-3) times the run's peak |dtheta_ref_i|. A relative threshold, so that a
    reference that is never exactly at rest (a filtered square wave, a shaped
    reference with decaying tails, a recorded signal) still has rests; a
    reference that never moves (peak 0) is at rest throughout.
``transition``
    an instant where the reference starts to move after having been at rest
    for at least ``min_rest`` (default 0.1 s), and t = 0. The start is moved
    back from the threshold crossing to the first sample of the rise (while
    |dtheta_ref| keeps decreasing backwards and is not 0), so a reference that
    is exactly at rest gets the first sample where it moves, as before, and
    one that is never at rest gets the minimum of |dtheta_ref| before the
    rise. Rests shorter than ``min_rest`` (for example the single sample at
    t = 0 where a square wave's first blend has zero velocity) do not start a
    new interval. Found from the recorded reference, so any waveform works.
``steady-state window`` (of length W)
    the last W seconds before each transition after the first, and before the
    end of the run; where the reference is at rest for less than W before
    that instant, the whole rest. Windows W = 1, 2, 3, 4 s are all reported
    (``WINDOWS_S``): the paper does not define its steady state, so a claim
    about it is only taken as reproduced if it holds for every window.
``*_max``
    max_t |x(t)| over the whole run.
``*_peak_to_peak``
    max_t x(t) - min_t x(t) over the whole run.
``vibration_steady_state_peak_to_peak`` (window ``window``) and ``..._<W>s``
    the paper's Table 2 "vibration peak-peak value": its text calls it "the peak-to-peak
    value of steady-state vibration" (Section 5.3), so max - min of alpha_i within each
    steady-state window, the largest over the windows (not over the whole run: that is
    ``vibration_peak_to_peak``, which the square wave's transients dominate).
``*_steady_state`` (window ``window``, default 2 s) and ``*_steady_state_<W>s``
    max |x(t)| over the union of the steady-state windows: the worst residual
    once the reference has been at rest for a while.
``vibration_rms``
    the RMS of alpha_i over each interval between two transitions, averaged
    over the intervals.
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

Comparing two controllers (:func:`outcome`): lower is better for every
metric compared; a difference no larger than the metric's resolution floor
(:func:`resolution_floors`) is a tie, not a win, because no sensor on the rig
could tell the two apart. The floors: tracking metrics, the encoder's joint
resolution 2 pi / (4 lines Kg_i) (1024 lines, gears 100 / 50: 0.00088 /
0.00176 deg); vibration metrics, the strain gauge's noise std (0.05 deg on
the virtual rig, our choice, ftlm/parameter_sets.py); settling times, one
communication step. The simulation uses the same figures: they are the
resolution of the rig the paper simulates.
"""
from __future__ import annotations

import math

import numpy as np

DEG = 180.0 / math.pi
REST_FRACTION = 1e-3
MIN_REST_S = 0.1
WINDOWS_S = (1.0, 2.0, 3.0, 4.0)


def _moving(reference_velocity, rest_fraction: float) -> np.ndarray:
    """Samples where the reference moves (see "at rest" in the module doc)."""
    speed = np.abs(np.asarray(reference_velocity, dtype=float))
    peak = float(np.max(speed)) if speed.size else 0.0
    if not peak > 0.0:
        return np.zeros(speed.shape, dtype=bool)
    return speed > rest_fraction * peak


def transitions(time, reference_velocity, rest_fraction: float = REST_FRACTION,
                min_rest: float = MIN_REST_S) -> list[int]:
    """Sample indices where the reference starts to move (t = 0 included); module doc."""
    time = np.asarray(time, dtype=float)
    speed = np.abs(np.asarray(reference_velocity, dtype=float))
    moving = _moving(speed, rest_fraction)
    if len(time) != len(moving):
        raise ValueError(f"transitions: {len(time)} times but {len(moving)} reference velocities")
    starts = np.flatnonzero(moving[1:] & ~moving[:-1]) + 1
    stops = np.flatnonzero(~moving[1:] & moving[:-1]) + 1   # first sample at rest
    found = [0]
    for start in starts.tolist():
        previous = stops[stops <= start]
        rest_begin = int(previous[-1]) if previous.size else 0
        if time[start] - time[rest_begin] < min_rest - 1e-12:
            continue   # a short pause inside one motion
        k = start
        while k > rest_begin and 0.0 < speed[k - 1] < speed[k]:
            k -= 1
        if k > found[-1]:
            found.append(k)
    return found


def _rest_start(moving: np.ndarray, begin: int, end: int) -> int:
    """First index in [begin, end) from which the reference stays at rest (end if never)."""
    segment = moving[begin:end]
    if not segment.any():
        return begin
    return begin + int(np.flatnonzero(segment)[-1]) + 1


def steady_state_mask(time, reference_velocity, window: float = 2.0,
                      rest_fraction: float = REST_FRACTION, min_rest: float = MIN_REST_S) -> np.ndarray:
    """Boolean mask of the steady-state windows of length ``window`` (module doc)."""
    time = np.asarray(time, dtype=float)
    moving = _moving(reference_velocity, rest_fraction)
    bounds = transitions(time, reference_velocity, rest_fraction, min_rest)[1:] + [len(time)]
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


def window_key(base: str, window: float) -> str:
    """Metric key of a steady-state metric for one window, e.g. ``tracking_error_steady_state_3s_deg``."""
    stem = base[:-len("_deg")] if base.endswith("_deg") else base
    return f"{stem}_{window:g}s_deg"


def unit_of(key: str) -> str:
    """The unit of a metrics key, from its suffix (``_deg``, ``_rad``, ``_Nm``, ``_s``)."""
    for suffix, unit in (("_deg", "deg"), ("_rad", "rad"), ("_Nm", "N m"), ("_s", "s")):
        if key.endswith(suffix):
            return unit
    return "N^2 m^2 s" if key == "control_energy" else "1"


STEADY_STATE_BASES = ("tracking_error_steady_state_deg", "vibration_steady_state_deg",
                      "vibration_steady_state_peak_to_peak_deg")


def steady_state_windows(time, reference_velocity, window: float = 2.0,
                         rest_fraction: float = REST_FRACTION, min_rest: float = MIN_REST_S) -> list[np.ndarray]:
    """The sample indices of each steady-state window (one per interval between transitions that
    has a rest; :func:`steady_state_mask` is their union)."""
    mask = steady_state_mask(time, reference_velocity, window, rest_fraction, min_rest)
    return [np.arange(begin, end)[mask[begin:end]] for begin, end in _intervals(time, reference_velocity)
            if mask[begin:end].any()]


def steady_state_peak_to_peak(time, signal, reference_velocity, window: float = 2.0) -> float:
    """Max over the steady-state windows of max - min of ``signal`` within the window (NaN if
    the run has none)."""
    signal = np.asarray(signal, dtype=float)
    spans = [float(np.ptp(signal[i])) for i in steady_state_windows(time, reference_velocity, window)]
    return max(spans) if spans else math.nan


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
    windows=WINDOWS_S,
) -> dict[str, list[float]]:
    """All metrics of one run. Arrays are shaped (2, n_samples) in SI units.

    ``windows`` must be :data:`WINDOWS_S` for the result to have the keys of
    :data:`KEYS` (other windows add their own keys)."""
    time = np.asarray(time, dtype=float)
    theta, theta_ref, dtheta_ref, alpha, tau = (
        np.asarray(a, dtype=float) for a in (theta, theta_ref, dtheta_ref, alpha, tau)
    )
    error = theta - theta_ref
    result: dict[str, list[float]] = {key: [] for key in KEYS}

    def peak(values, mask):
        return float(np.max(np.abs(values[mask]))) if mask.any() else math.nan

    for j in range(2):
        e_deg, a_deg = error[j] * DEG, alpha[j] * DEG
        # the main steady-state keys (window ``window``), then one set of keys per window
        for keys, w in ((STEADY_STATE_BASES, window),
                        *((tuple(window_key(b, w) for b in STEADY_STATE_BASES), w) for w in windows)):
            steady = steady_state_mask(time, dtheta_ref[j], w)
            for key, values in zip(keys[:2], (e_deg, a_deg)):
                result.setdefault(key, []).append(peak(values, steady))
            result.setdefault(keys[2], []).append(steady_state_peak_to_peak(time, a_deg, dtheta_ref[j], w))
        result["tracking_error_max_deg"].append(float(np.max(np.abs(e_deg))))
        result["tracking_error_peak_to_peak_deg"].append(float(np.ptp(e_deg)))
        result["vibration_max_deg"].append(float(np.max(np.abs(a_deg))))
        result["vibration_peak_to_peak_deg"].append(float(np.ptp(a_deg)))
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
    *(window_key("tracking_error_steady_state_deg", w) for w in WINDOWS_S),
    "vibration_max_deg",
    "vibration_peak_to_peak_deg",
    "vibration_steady_state_deg",
    *(window_key("vibration_steady_state_deg", w) for w in WINDOWS_S),
    "vibration_steady_state_peak_to_peak_deg",
    *(window_key("vibration_steady_state_peak_to_peak_deg", w) for w in WINDOWS_S),
    "vibration_rms_deg",
    "vibration_settling_time_s",
    "tracking_settling_time_s",
    "torque_peak_Nm",
    "torque_rms_Nm",
    "control_energy",
    "barrier_margin_min_rad",
)


# --------------------------------------------------------------------------------------
# comparing two controllers: resolution floors, win / tie / loss
# --------------------------------------------------------------------------------------
RIG_ENCODER_LINES = 1024.0          # paper Section 5.1
RIG_STRAIN_GAUGE_NOISE_DEG = 0.05   # the virtual rig's strain-gauge noise std (our choice)


def resolution_floors(encoder_lines: float = RIG_ENCODER_LINES, gear_ratios=None,
                      strain_gauge_noise_deg=(RIG_STRAIN_GAUGE_NOISE_DEG, RIG_STRAIN_GAUGE_NOISE_DEG),
                      step_size: float = 1e-3) -> dict[str, list[float]]:
    """The smallest resolvable difference per kind of metric, ``[joint 1, joint 2]``.

    ``tracking_deg``: the encoder's joint resolution 2 pi / (4 lines Kg_i)
    (ftlm_plant.sensors.encoder_resolution; Kg = the vendor's 100 / 50 by
    default); ``vibration_deg``: the strain gauge's noise std; ``time_s``:
    one communication step."""
    from ftlm_plant.parameters import VENDOR_GEAR_RATIO1, VENDOR_GEAR_RATIO2
    from ftlm_plant.sensors import encoder_resolution

    gears = gear_ratios if gear_ratios is not None else (VENDOR_GEAR_RATIO1, VENDOR_GEAR_RATIO2)
    if not encoder_lines > 0 or not all(g > 0 for g in gears):
        raise ValueError(f"resolution floors: encoder_lines = {encoder_lines!r} and gear ratios "
                         f"{tuple(gears)!r} must be > 0")
    return {
        "tracking_deg": [encoder_resolution(encoder_lines, g) * DEG for g in gears],
        "vibration_deg": [float(v) for v in strain_gauge_noise_deg],
        "time_s": [float(step_size)] * 2,
    }


def floor_of(key: str, floors: dict, joint: int) -> float:
    """The resolution floor of metric ``key`` (0 for torques, energies and margins: known exactly)."""
    if key.startswith("tracking_error"):
        return floors["tracking_deg"][joint]
    if key.startswith("vibration_") and key.endswith("_deg"):
        return floors["vibration_deg"][joint]
    if key.endswith("_s"):
        return floors["time_s"][joint]
    return 0.0


WIN, TIE, LOSS = "win", "tie", "loss"


def outcome(ours: float, theirs: float, floor: float) -> str:
    """``win`` if ours is lower than theirs by more than ``floor``, ``loss`` if higher by more,
    else ``tie`` (lower is better). A NaN on either side is a loss: nothing was measured."""
    if not (math.isfinite(ours) and math.isfinite(theirs)):
        return LOSS
    if ours < theirs - floor:
        return WIN
    if ours > theirs + floor:
        return LOSS
    return TIE
