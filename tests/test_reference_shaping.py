"""Input shaping of the reference (issue 15 item 1): impulse sequences, residual vibration,
shaped references and their derivatives, the plant's clamped-hub modes, the Reference FMU."""
import math

import numpy as np
import pytest
from scipy.linalg import eig

from fmu_tools import OpenedFMU
from ftlm_controller.reference import (DEFAULT_EI_TOLERANCE, DEFAULT_PLANT_MODES, EI, NO_SHAPER, STEP, ZV, ZVD,
                                       ReferenceError, ReferenceGenerator, ReferenceParams, cascade,
                                       residual_vibration, shaper_impulses, shaper_parameters)
from ftlm_plant import PlantParameters, clamped_hub_modes, mass_matrix, model_constants
from ftlm_plant.dynamics import damping_matrix, stiffness_matrix

MODES = [(8.0, 0.0), (8.29, 0.026), (18.5, 0.26), (3.0, 0.7)]
REFERENCES = ("theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref")
ALPHA, THETA = [1, 3], [0, 2]

# the issue's working configuration: ZVD on the first mode, ZV on the second, both joints
SHAPED = shaper_parameters(DEFAULT_PLANT_MODES, (ZVD, ZV))


# ------------------------------------------------------------------ impulse sequences

@pytest.mark.parametrize("kind", [ZV, ZVD, EI])
@pytest.mark.parametrize("omega, zeta", MODES)
def test_amplitudes_sum_to_one_are_positive_and_start_at_zero(kind, omega, zeta):
    impulses = shaper_impulses(kind, omega, zeta)
    amplitudes = [a for a, _ in impulses]
    times = [t for _, t in impulses]
    assert sum(amplitudes) == pytest.approx(1.0, abs=1e-15)
    assert all(a > 0 for a in amplitudes)
    assert times[0] == 0.0 and times == sorted(times)
    damped_half_period = math.pi / (omega * math.sqrt(1 - zeta * zeta))
    assert times[-1] == pytest.approx(damped_half_period * (1 if kind == ZV else 2), rel=1e-15)


def test_cascade_multiplies_amplitudes_and_adds_times():
    first, second = shaper_impulses(ZVD, *MODES[1]), shaper_impulses(ZV, *MODES[2])
    both = cascade(first, second)
    assert len(both) == 6 and sum(a for a, _ in both) == pytest.approx(1.0, abs=1e-15)
    assert both[4] == (first[2][0] * second[0][0], first[2][1] + second[0][1])
    assert cascade(first) == first and shaper_impulses(NO_SHAPER, 1.0, 0.1) == ((1.0, 0.0),)


@pytest.mark.parametrize("omega, zeta", MODES)
def test_residual_vibration_at_the_design_mode(omega, zeta):
    assert residual_vibration(shaper_impulses(ZV, omega, zeta), omega, zeta) < 1e-14
    assert residual_vibration(shaper_impulses(ZVD, omega, zeta), omega, zeta) < 1e-14
    ei = residual_vibration(shaper_impulses(EI, omega, zeta), omega, zeta)
    assert ei <= DEFAULT_EI_TOLERANCE + 1e-15
    if zeta == 0.0:   # Singhose's undamped EI: exactly V at the design mode
        assert ei == pytest.approx(DEFAULT_EI_TOLERANCE, rel=1e-12)
    # ZVD is flat at its mode (zero derivative), ZV is not: +-5 % frequency error
    for kind, bound in ((ZVD, 0.01), (ZV, 0.1)):
        impulses = shaper_impulses(kind, omega, zeta)
        assert max(residual_vibration(impulses, omega * r, zeta) for r in (0.95, 1.05)) < bound


def test_ei_keeps_vibration_below_its_tolerance_over_20_percent():
    # Singhose's EI with V = 5 %: vibration <= V over about +-20 % of the design frequency
    for omega, zeta in [(8.0, 0.0), DEFAULT_PLANT_MODES[0]]:
        impulses = shaper_impulses(EI, omega, zeta)
        ratios = np.linspace(0.81, 1.19, 77)
        assert max(residual_vibration(impulses, omega * r, zeta) for r in ratios) <= DEFAULT_EI_TOLERANCE + 1e-15
        assert residual_vibration(impulses, omega * 0.7, zeta) > DEFAULT_EI_TOLERANCE


def _oscillator_vibration(impulses, omega, zeta, t):
    """Deviation from 1 of x'' + 2 zeta omega x' + omega^2 x = omega^2 u for u = sum_k A_k step(t - t_k),
    from the closed-form step response (independent of residual_vibration's formula)."""
    wd = omega * math.sqrt(1 - zeta * zeta)
    x = np.zeros_like(t)
    for a, tk in impulses:
        s = np.clip(t - tk, 0.0, None)
        step = 1 - np.exp(-zeta * omega * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta * zeta) * np.sin(wd * s))
        x += a * np.where(t >= tk, step, 0.0)
    return x - 1.0


@pytest.mark.parametrize("kind", [ZV, ZVD, EI])
def test_residual_vibration_is_the_ratio_of_oscillator_amplitudes(kind):
    omega, zeta = 8.29, 0.026
    for off in (1.0, 1.12):   # at the design mode and 12 % off it
        impulses = shaper_impulses(kind, omega, zeta)
        t = 2.0 + np.linspace(0.0, 2 * math.pi / omega, 4001)   # one period after the last impulse
        envelope = np.exp(zeta * omega * off * t)
        shaped = np.abs(_oscillator_vibration(impulses, omega * off, zeta, t) * envelope).max()
        unshaped = np.abs(_oscillator_vibration(((1.0, 0.0),), omega * off, zeta, t) * envelope).max()
        # residual_vibration is normalised by a unit impulse at t_n; the unshaped step began at 0
        t_n = impulses[-1][1]
        expected = residual_vibration(impulses, omega * off, zeta) * math.exp(zeta * omega * off * t_n)
        assert shaped / unshaped == pytest.approx(expected, abs=2e-6)


# ------------------------------------------------------------------ the shaped reference

CASES = {
    "square_zvd_zv": ReferenceParams(**SHAPED),
    "step_ei_ei": ReferenceParams(waveform_1=STEP, waveform_2=STEP, phase_1=0.5, phase_2=1.0,
                                  **shaper_parameters(DEFAULT_PLANT_MODES, (EI, EI))),
    "sine_zv_per_joint": ReferenceParams(waveform_1=2, waveform_2=2, period_1=3.0, phase_2=0.4,
                                         **shaper_parameters([(5.0, 0.1)], (ZV,), joints=(1,)),
                                         **shaper_parameters([(12.0, 0.0), (30.0, 0.05)], (ZVD, EI), joints=(2,))),
}


@pytest.mark.parametrize("name", CASES)
def test_shaped_derivatives_match_finite_differences(name):
    gen = ReferenceGenerator(CASES[name])
    assert all(s is not None for s in gen.shapers)
    h = 1e-6
    for t in np.linspace(0.0, 25.0, 2001):
        p, v, a = gen.evaluate(t)
        pp, vp, _ = gen.evaluate(t + h)
        pm, vm, _ = gen.evaluate(t - h)
        np.testing.assert_allclose(v, (pp - pm) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-4)


@pytest.mark.parametrize("name", CASES)
def test_shaped_reference_is_the_weighted_sum_of_shifted_references(name):
    shaped = ReferenceGenerator(CASES[name])
    plain = ReferenceGenerator(ReferenceParams.plain(
        **{k: v for k, v in CASES[name].as_dict().items() if "_shaper_" not in k}))
    assert plain.shapers == (None, None)
    for t in np.linspace(0.0, 12.0, 97):
        for j in (0, 1):
            expected = sum(a * np.array([x[j] for x in plain.evaluate_scalars(t - d)]) for a, d in shaped.shapers[j])
            np.testing.assert_allclose([x[j] for x in shaped.evaluate_scalars(t)], expected, rtol=0, atol=1e-15)


def test_shaped_step_reaches_the_same_final_value_later_within_the_limits():
    base = dict(waveform_1=STEP, waveform_2=STEP, phase_1=0.5, phase_2=0.5)
    plain = ReferenceGenerator(ReferenceParams.plain(**base))
    shaped = ReferenceGenerator(ReferenceParams(**base, **SHAPED))
    T1, T2 = plain.transition_durations
    delay = shaped.shaper_durations[0]
    assert delay == pytest.approx(math.pi / DEFAULT_PLANT_MODES[0][0] / math.sqrt(1 - DEFAULT_PLANT_MODES[0][1] ** 2) * 2
                                  + math.pi / DEFAULT_PLANT_MODES[1][0] / math.sqrt(1 - DEFAULT_PLANT_MODES[1][1] ** 2))
    assert 0.9 < delay < 0.95   # the issue's "about 0.93 s of added delay"
    p0, _, _ = shaped.evaluate(0.5)
    assert np.all(p0 == 0.0)
    done = 0.5 + max(T1, T2) + delay
    p, v, a = shaped.evaluate(done + 1e-9)
    np.testing.assert_allclose(p, np.radians([15, 10]), rtol=1e-15, atol=0)
    assert np.all(v == 0) and np.all(a == 0)
    assert not np.allclose(shaped.evaluate(done - 0.05)[0], np.radians([15, 10]), rtol=1e-6)
    # positive amplitudes: a convex combination keeps the velocity and acceleration limits
    t = np.arange(0.0, 3.0, 1e-3)
    V, A = (np.array(x) for x in zip(*(shaped.evaluate(s)[1:] for s in t)))
    assert np.all(np.abs(V).max(axis=0) <= np.array([2.35, 2.0]) * (1 + 1e-12))
    assert np.all(np.abs(A).max(axis=0) <= np.array([4.45, 5.0]) * (1 + 1e-12))


def test_the_default_reference_is_shaped_zvd_zv_at_the_default_plants_modes():
    params = ReferenceParams()
    expected = cascade(shaper_impulses(ZVD, *DEFAULT_PLANT_MODES[0]), shaper_impulses(ZV, *DEFAULT_PLANT_MODES[1]))
    assert params.shaper(1) == params.shaper(2) == expected
    assert ReferenceParams(**SHAPED) == params   # the helper's shaper at the default plant's modes
    delays = ReferenceGenerator().shaper_durations
    assert delays[0] == delays[1] and 0.9 < delays[0] < 0.95
    # the plain reference: no shaper, and a mode's values alone do nothing while its shaper is off
    plain = ReferenceParams.plain()
    assert plain.shaper(1) is None and plain.shaper(2) is None
    assert ReferenceGenerator(plain).shaper_durations == (0.0, 0.0)
    off = ReferenceGenerator(ReferenceParams.plain(mode1_omega_1=3.0, mode2_zeta_2=0.5))
    on = ReferenceGenerator(plain)
    for t in np.linspace(0, 20, 401):
        assert off.evaluate_scalars(t) == on.evaluate_scalars(t)


@pytest.mark.parametrize("name, value, message", [
    ("mode1_zeta_1", -0.1, "mode1_zeta_1 = -0.1: must be in [0, 1)"),
    ("mode2_zeta_2", 1.0, "mode2_zeta_2 = 1.0: must be in [0, 1)"),
    ("mode1_omega_2", 0.0, "mode1_omega_2 = 0.0: must be > 0"),
    ("mode2_omega_1", -8.0, "mode2_omega_1 = -8.0: must be > 0"),
    ("mode1_omega_1", math.inf, "mode1_omega_1 = inf: must be finite"),
    ("mode1_shaper_1", 4, "mode1_shaper_1 = 4: must be 0 (none), 1 (ZV), 2 (ZVD) or 3 (EI)"),
    ("mode2_shaper_2", -1, "mode2_shaper_2 = -1: must be 0 (none)"),
    ("ei_tolerance_1", 1.0, "ei_tolerance_1 = 1.0: must be in [0, 1)"),
    ("ei_tolerance_2", math.nan, "ei_tolerance_2 = nan: must be finite"),
])
def test_bad_shaper_parameters_are_named(name, value, message):
    with pytest.raises(ReferenceError) as raised:
        ReferenceParams(**{name: value})
    assert str(raised.value).startswith(message)


def test_shaper_parameters_helper():
    per_joint = shaper_parameters([(5.0, 0.1)], (EI,), joints=(2,), ei_tolerance=0.1)
    assert per_joint == {"mode1_shaper_2": EI, "mode1_omega_2": 5.0, "mode1_zeta_2": 0.1, "mode2_shaper_2": 0,
                         "ei_tolerance_2": 0.1}
    params = ReferenceParams.plain(**per_joint)
    assert params.shaper(1) is None and params.shaper(2) == shaper_impulses(EI, 5.0, 0.1, 0.1)
    with pytest.raises(ReferenceError, match="modes"):
        shaper_parameters([])
    with pytest.raises(ReferenceError, match="joints"):
        shaper_parameters([(5.0, 0.1)], (ZV,), joints=(3,))


# ------------------------------------------------------------------ the plant's clamped-hub modes

def _clamped_matrices(params):
    c = model_constants(params)
    m = mass_matrix(np.zeros(4), c)
    return (m[np.ix_(ALPHA, ALPHA)], damping_matrix(c)[np.ix_(ALPHA, ALPHA)],
            stiffness_matrix(c)[np.ix_(ALPHA, ALPHA)], m[np.ix_(ALPHA, THETA)])


def _modes_from_quadratic_eigenproblem(params):
    """Independent solve: (lambda^2 M + lambda D + K) v = 0 as the linearised pencil
    [[0, I], [-K, -D]] v = lambda [[I, 0], [0, M]] v (scipy's QZ, no inverse of M)."""
    m, d, k, _ = _clamped_matrices(params)
    z, i = np.zeros((2, 2)), np.eye(2)
    lam = eig(np.block([[z, i], [-k, -d]]), np.block([[i, z], [z, m]]), right=False)
    return sorted((abs(x), -x.real / abs(x)) for x in lam if x.imag > 0)


@pytest.mark.parametrize("params", [
    PlantParameters(),
    PlantParameters(m_payload=0.1, Ks2=6.9, B_link1=0.05),
    PlantParameters(J_link2=0.0064, lc2=0.1, Ks1=30.0),
])
def test_clamped_hub_modes_match_an_independent_eigen_solve(params):
    modes = clamped_hub_modes(params)
    assert len(modes) == 2
    np.testing.assert_allclose(modes, _modes_from_quadratic_eigenproblem(params), rtol=1e-12)
    # and the characteristic polynomial det(M s^2 + D s + K) vanishes at each pole
    m, d, k, _ = _clamped_matrices(params)
    for omega, zeta in modes:
        s = complex(-zeta * omega, omega * math.sqrt(1 - zeta * zeta))
        assert abs(np.linalg.det(m * s * s + d * s + k)) < 1e-9 * abs(np.linalg.det(m)) * omega ** 4


def test_default_plant_modes_are_the_issues_and_the_reference_defaults():
    modes = clamped_hub_modes(PlantParameters())
    # issue 15: "about 8.3 rad/s, damping 0.026, and 18.6 rad/s, damping 0.26"
    assert modes[0][0] == pytest.approx(8.3, abs=0.05) and modes[0][1] == pytest.approx(0.026, abs=0.0005)
    assert modes[1][0] == pytest.approx(18.6, abs=0.1) and modes[1][1] == pytest.approx(0.26, abs=0.005)
    # without damping they are the undamped clamped frequencies sqrt(eig(K, M))
    undamped = clamped_hub_modes(PlantParameters(B_link1=0.0, B_link2=0.0))
    m, _, k, _ = _clamped_matrices(PlantParameters())
    np.testing.assert_allclose([w for w, _ in undamped], np.sqrt(np.sort(eig(k, m, right=False).real)), rtol=1e-12)
    assert all(0.0 <= z < 1e-12 for _, z in undamped)   # never negative: a valid shaper parameter
    ReferenceParams(**shaper_parameters(undamped))
    # the Reference's defaults (ftlm_controller cannot import ftlm_plant): 16 significant digits of these
    np.testing.assert_allclose(DEFAULT_PLANT_MODES, modes, rtol=1e-13)
    assert all(float(f"{x:.16g}") == x for mode in DEFAULT_PLANT_MODES for x in mode)
    defaults = ReferenceParams()
    assert (defaults.mode1_omega_1, defaults.mode1_zeta_2, defaults.mode2_omega_2, defaults.mode2_zeta_1) == (
        DEFAULT_PLANT_MODES[0][0], DEFAULT_PLANT_MODES[0][1], DEFAULT_PLANT_MODES[1][0], DEFAULT_PLANT_MODES[1][1])


def _clamped_deflection(reference, stop, dt=1e-3):
    """alpha(t) of the linearised plant with the hubs moving exactly as the reference
    (M_a alpha'' + D_a alpha' + K_a alpha = -M_at theta_ref''), RK4."""
    m, d, k, m_at = _clamped_matrices(PlantParameters())
    m_inv = np.linalg.inv(m)

    def f(t, x):
        forcing = -m_at @ np.array(reference.evaluate_scalars(t)[2])
        return np.concatenate([x[2:], m_inv @ (forcing - d @ x[2:] - k @ x[:2])])

    x, out = np.zeros(4), []
    for n in range(int(round(stop / dt))):
        t = n * dt
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x[:2].copy())
    return np.array(out)


def test_shaper_on_the_computed_modes_removes_the_clamped_links_residual_vibration():
    step = dict(waveform_1=STEP, waveform_2=STEP, phase_1=0.1, phase_2=0.1)
    modes = clamped_hub_modes(PlantParameters())
    window = slice(2000, 3000)   # 2-3 s: after the blends (0.58 s) and the shaper (0.93 s)

    def residual(**shaping):
        return np.abs(_clamped_deflection(ReferenceGenerator(ReferenceParams.plain(**step, **shaping)), 3.0)[window]).max()

    unshaped = residual()
    assert unshaped > 1e-3   # rad: the unshaped command leaves the links ringing
    assert residual(**shaper_parameters(modes, (ZVD, ZV))) < 1e-5 * unshaped
    assert residual(**shaper_parameters(modes, (ZV, ZV))) < 1e-5 * unshaped
    # a shaper for modes 20 % off leaves much more
    wrong = [(1.2 * w, z) for w, z in modes]
    assert residual(**shaper_parameters(wrong, (ZV, ZV))) > 0.1 * unshaped


# ------------------------------------------------------------------ the Reference FMU

def _run_fmu(path, start_values, steps=20000, dt=1e-3):
    fmu = OpenedFMU(str(path))
    try:
        fmu.initialize(start_values)
        refs = [fmu.vr[n] for n in REFERENCES]
        rows = [fmu.slave.getReal(refs)]
        for k in range(steps):
            t = k * dt
            fmu.slave.doStep(t, (k + 1) * dt - t)
            rows.append(fmu.slave.getReal(refs))
        return np.array(rows)
    finally:
        fmu.close()


def _package(params, steps=20000, dt=1e-3):
    gen = ReferenceGenerator(params)
    return np.array([[x for pair in gen.evaluate_scalars(k * dt) for x in pair] for k in range(steps + 1)])


def test_fmu_equals_the_package_bit_for_bit_when_shaped(built_fmu):
    settings = dict(SHAPED, mode1_shaper_2=EI, mode2_shaper_2=EI, ei_tolerance_2=0.08, waveform_2=2, phase_2=0.3)
    through_fmi = _run_fmu(built_fmu("Reference"), settings)
    package = _package(ReferenceParams(**settings))
    assert np.abs(through_fmi[:, 0]).max() > 0.2
    assert np.array_equal(through_fmi.view(np.int64), package.view(np.int64))


def test_fmu_defaults_are_the_packages(built_fmu):
    from fmpy import read_model_description

    md = read_model_description(built_fmu("Reference"))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    types = {v.name: v.type for v in md.modelVariables}
    for name, value in ReferenceParams().as_dict().items():
        # Real start values are the defaults' repr (fmu_src/build.py): pythonfmu's "%.16g" stated
        # amplitude_2 = radians(10), which needs 17 digits, one ulp off
        if types[name] == "Real":
            assert starts[name] == repr(float(value)) and float(starts[name]) == value, name
        else:
            assert int(starts[name]) == value, name
    assert int(starts["mode1_shaper_1"]) == ZVD and int(starts["mode2_shaper_2"]) == ZV
    assert float(starts["mode2_omega_2"]) == DEFAULT_PLANT_MODES[1][0]


@pytest.mark.parametrize("name, value", [("mode1_zeta_1", -0.02), ("mode2_zeta_2", 1.0), ("mode1_omega_2", 0.0),
                                         ("mode1_shaper_1", 7)])
def test_fmu_refuses_bad_shaper_parameters_naming_the_value(built_fmu, name, value):
    """Logged at status Error during initialization; every step is refused (pythonfmu
    cannot return fmi2Error: see fmu_src/adapter_core.py)."""
    from fmpy.fmi1 import FMICallException

    fmu = OpenedFMU(str(built_fmu("Reference")))
    try:
        fmu.initialize({name: value})
        errors = [text for status, text in fmu.messages if status == 3]
        assert errors and f"invalid parameter: {name} = {value!r}" in errors[0]
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, 1e-3)
    finally:
        fmu.close()
