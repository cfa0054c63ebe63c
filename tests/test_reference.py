"""Reference generator: derivatives, continuity, limits, validation."""
import math

import numpy as np
import pytest

from ftlm_controller import ReferenceError, ReferenceGenerator, ReferenceParams
from ftlm_controller.reference import QUINTIC_PEAK_ACCELERATION, QUINTIC_PEAK_VELOCITY, quintic_blend

# the plain waveforms (shapers off: ReferenceParams.plain); the shaped ones: test_reference_shaping.py
CASES = {
    "square": ReferenceParams.plain(),
    "square_phase_offset": ReferenceParams.plain(phase_1=1.3, phase_2=-2.0, offset_1=0.1, amplitude_2=-0.2, period_2=4.0),
    "step": ReferenceParams.plain(waveform_1=1, waveform_2=1, phase_1=0.5, phase_2=2.0),
    "sine": ReferenceParams.plain(waveform_1=2, waveform_2=2, period_1=3.0, phase_2=0.4, offset_2=0.05),
}


@pytest.mark.parametrize("name", CASES)
def test_derivatives_match_finite_differences(name):
    gen = ReferenceGenerator(CASES[name])
    h = 1e-6
    for t in np.linspace(0.0, 25.0, 2001):
        p, v, a = gen.evaluate(t)
        pp, vp, _ = gen.evaluate(t + h)
        pm, vm, _ = gen.evaluate(t - h)
        np.testing.assert_allclose(v, (pp - pm) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-4)   # O(h) FD error at blend edges (jerk jumps)


@pytest.mark.parametrize("name", ["square", "square_phase_offset", "step"])
def test_continuity_and_limits(name):
    prm = CASES[name]
    gen = ReferenceGenerator(prm)
    t = np.arange(0.0, 25.0, 1e-4)
    P, V, A = (np.array(x) for x in zip(*(gen.evaluate(x) for x in t)))
    vmax = np.array([prm.max_velocity_1, prm.max_velocity_2])
    amax = np.array([prm.max_acceleration_1, prm.max_acceleration_2])
    assert np.all(np.max(np.abs(V), axis=0) <= vmax * (1 + 1e-9))
    assert np.all(np.max(np.abs(A), axis=0) <= amax * (1 + 1e-9))
    # the limit that sets T is reached (the blend is as short as allowed)
    assert np.any(np.isclose(np.max(np.abs(V), axis=0), vmax, rtol=1e-3)
                  | np.isclose(np.max(np.abs(A), axis=0), amax, rtol=1e-3))
    # continuity: jumps between samples bounded by the limits
    assert np.all(np.max(np.abs(np.diff(P, axis=0)), axis=0) <= vmax * 1e-4 * 1.001)
    assert np.all(np.max(np.abs(np.diff(V, axis=0)), axis=0) <= amax * 1e-4 * 1.001)
    jerk_bound = 60 * np.array([abs(prm.amplitude_1), abs(prm.amplitude_2)]) / np.array(gen.transition_durations) ** 3
    assert np.all(np.max(np.abs(np.diff(A, axis=0)), axis=0) <= jerk_bound * 1e-4 * 1.001)


def test_square_defaults_levels_and_transitions():
    gen = ReferenceGenerator()
    p, v, a = gen.evaluate(0.0)
    assert np.all(p == 0) and np.all(v == 0) and np.all(a == 0)        # starts at 0
    T1, T2 = gen.transition_durations
    assert T1 == pytest.approx(max(1.875 * math.radians(15) / 2.35, math.sqrt(5.7735 * math.radians(15) / 4.45)), rel=1e-4)
    assert T2 == pytest.approx(max(1.875 * math.radians(10) / 2.0, math.sqrt(5.7735 * math.radians(10) / 5.0)), rel=1e-4)
    np.testing.assert_allclose(gen.evaluate(3.0)[0], np.radians([15, 10]))
    np.testing.assert_allclose(gen.evaluate(8.0)[0], [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(gen.evaluate(13.0)[0], np.radians([15, 10]))
    assert QUINTIC_PEAK_VELOCITY == pytest.approx(max(quintic_blend(u)[1] for u in np.linspace(0, 1, 100001)), rel=1e-9)
    assert QUINTIC_PEAK_ACCELERATION == pytest.approx(max(quintic_blend(u)[2] for u in np.linspace(0, 1, 100001)), rel=1e-8)


def test_step_and_sine_values():
    gen = ReferenceGenerator(CASES["step"])
    assert np.all(gen.evaluate(0.4)[0] == 0.0)
    np.testing.assert_allclose(gen.evaluate(30.0)[0], np.radians([15, 10]))
    gen = ReferenceGenerator(ReferenceParams.plain(waveform_1=2, amplitude_1=0.2, period_1=4.0, phase_1=1.0))
    p, v, a = gen.evaluate(2.0)
    w = 2 * math.pi / 4
    assert p[0] == pytest.approx(0.2 * math.sin(w)) and v[0] == pytest.approx(0.2 * w * math.cos(w))
    assert a[0] == pytest.approx(-0.2 * w * w * math.sin(w))


def test_validation_names_the_parameter():
    with pytest.raises(ReferenceError, match="period_2"):
        ReferenceParams(period_2=0.0)
    with pytest.raises(ReferenceError, match="waveform_1"):
        ReferenceParams(waveform_1=3)
    with pytest.raises(ReferenceError, match="max_acceleration_1"):
        ReferenceParams(max_acceleration_1=-1.0)
    with pytest.raises(ReferenceError, match="amplitude_2"):
        ReferenceParams(amplitude_2=float("nan"))
    with pytest.raises(ReferenceError, match="period_1"):          # square too fast for its blends
        ReferenceParams(period_1=0.5)
    with pytest.raises(ReferenceError, match="frequency_1"):
        ReferenceParams.from_dict({"frequency_1": 1.0})
    p = ReferenceParams.from_dict({"amplitude_1": 0.3, "transition_time_1": 1.0})
    assert p.transition_duration(1) == 1.0 and ReferenceParams.from_dict(p.as_dict()) == p
