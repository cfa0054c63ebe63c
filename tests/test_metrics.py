"""The metric definitions of ftlm_analysis.metrics on synthetic signals."""
import math

import numpy as np
import pytest

from ftlm_analysis import metrics

DT = 1e-3


def _square_reference(time, period=10.0, ramp=0.5):
    """A reference moving during [0, ramp) and [period/2, period/2 + ramp)."""
    velocity = np.zeros_like(time)
    for start in (0.0, period / 2):
        velocity[(time >= start) & (time < start + ramp)] = 1.0
    return velocity


def test_transitions_found_at_reference_motion_starts():
    time = np.arange(0.0, 10.0, DT)
    velocity = _square_reference(time)
    assert metrics.transitions(time, velocity) == [0, 5000]


def test_steady_state_windows_are_the_last_seconds_before_transitions():
    time = np.arange(0.0, 10.0, DT)
    velocity = _square_reference(time)
    mask = metrics.steady_state_mask(time, velocity, window=2.0)
    inside = time[mask]
    # Two windows: [2.999, 4.999] and [7.999, 9.999].
    assert inside.min() == pytest.approx(2.999, abs=1.5e-3)
    assert np.all((inside <= 5.0) | (inside >= 7.99))
    assert mask.sum() == pytest.approx(2 * 2001, abs=4)


def test_steady_state_window_never_contains_reference_motion():
    time = np.arange(0.0, 4.0, DT)
    velocity = np.zeros_like(time)
    velocity[(time >= 1.0) & (time < 3.5)] = 1.0  # plateau shorter than the window
    mask = metrics.steady_state_mask(time, velocity, window=2.0)
    assert not np.any(mask & (velocity != 0))
    assert mask[time >= 3.5].all()


def test_run_metrics_on_known_signals():
    time = np.arange(0.0, 10.0, DT)
    velocity = _square_reference(time)
    theta_ref = np.vstack([np.zeros_like(time), np.zeros_like(time)])
    # Error: a 2 deg bump early, then a constant 0.1 deg residual.
    error_deg = np.where(time < 1.0, 2.0 * np.sin(math.pi * time), 0.1)
    theta = theta_ref + np.radians(np.vstack([error_deg, -error_deg]))
    # Vibration: decaying oscillation after each transition.
    since = np.where(time < 5.0, time, time - 5.0)
    alpha_deg = 1.5 * np.exp(-since) * np.cos(2 * math.pi * 3 * since)
    alpha = np.radians(np.vstack([alpha_deg, 0.5 * alpha_deg]))
    tau = np.vstack([np.full_like(time, 2.0), np.where(time < 5.0, 1.0, -3.0)])
    result = metrics.run_metrics(
        time, theta, theta_ref, np.vstack([velocity, velocity]), alpha, tau, k_b=[0.6, 0.4]
    )
    assert result["tracking_error_max_deg"] == pytest.approx([2.0, 2.0], abs=1e-5)
    assert result["tracking_error_peak_to_peak_deg"][0] == pytest.approx(2.0, abs=1e-5)
    assert result["tracking_error_peak_to_peak_deg"][1] == pytest.approx(2.0, abs=1e-5)
    assert result["tracking_error_steady_state_deg"] == pytest.approx([0.1, 0.1])
    assert result["vibration_max_deg"] == pytest.approx([1.5, 0.75])
    # Steady state: the envelope 1.5 e^-3 at the start of the last 2 s window.
    assert result["vibration_steady_state_deg"][0] == pytest.approx(1.5 * math.exp(-3.0), rel=2e-3)
    # The envelope falls below 0.1 deg after ln(15) = 2.708 s.
    assert result["vibration_settling_time_s"][0] == pytest.approx(math.log(15.0), abs=0.2)
    assert result["vibration_settling_time_s"][0] <= math.log(15.0) + 1e-9
    assert result["tracking_settling_time_s"] == pytest.approx([1.0, 1.0], abs=0.1)
    assert result["torque_peak_Nm"] == pytest.approx([2.0, 3.0])
    assert result["torque_rms_Nm"][1] == pytest.approx(math.sqrt((1.0 + 9.0) / 2), rel=1e-3)
    assert result["control_energy"][0] == pytest.approx(4.0 * time[-1], rel=1e-9)
    assert result["barrier_margin_min_rad"][0] == pytest.approx(0.6 - math.radians(2.0), rel=1e-6)
    assert set(result) == set(metrics.KEYS)


def test_vibration_rms_averages_half_periods():
    time = np.arange(0.0, 10.0, DT)
    velocity = _square_reference(time)
    alpha_deg = np.where(time < 5.0, 1.0, 3.0)  # RMS 1 then 3
    assert metrics.half_period_rms(time, alpha_deg, velocity) == pytest.approx(2.0)


def test_never_settling_counts_the_whole_interval():
    time = np.arange(0.0, 10.0, DT)
    velocity = _square_reference(time)
    signal = np.ones_like(time)
    assert metrics.settling_time(time, signal, velocity, band=0.1) == pytest.approx(4.999, abs=2e-3)
