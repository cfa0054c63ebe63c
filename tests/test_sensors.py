"""ftlm_plant.sensors: default off = truth; quantisation, seeded noise, filters, snapshots."""
import math

import numpy as np

from ftlm_plant import Plant, PlantParameters
from ftlm_plant.sensors import VelocityFilter, encoder_resolution, quantise

RIG = dict(encoder_lines=1024.0, deflection_noise_std1=1e-3, deflection_noise_std2=1e-3, noise_seed=5.0,
           encoder_velocity_cutoff=2 * math.pi * 40, deflection_velocity_cutoff=2 * math.pi * 2)


def _run(params, n=300):
    plant = Plant(params)
    rows = []
    for k in range(n):
        plant.step(3.0 * math.sin(0.01 * k), 1.5, 1e-3)
        rows.append(plant.measured_state + plant.state)
    return plant, np.array(rows)


def test_defaults_measure_the_truth_exactly():
    _, rows = _run(PlantParameters())
    assert np.array_equal(rows[:, :8], rows[:, 8:])


def test_encoder_resolution_is_the_rigs():
    assert encoder_resolution(1024, 100) == 2 * math.pi / (4 * 1024 * 100)
    q = encoder_resolution(1024, 50)
    assert quantise(0.4 * q, q) == 0.0 and quantise(1.6 * q, q) == 2 * q


def test_rig_sensors_quantise_add_seeded_noise_and_filter():
    _, a = _run(PlantParameters(**RIG))
    _, b = _run(PlantParameters(**RIG))
    assert np.array_equal(a, b)                                   # deterministic
    q1 = encoder_resolution(1024, 100)
    assert np.allclose(np.round(a[:, 0] / q1) * q1, a[:, 0])      # theta1 on the encoder grid
    noise = a[:, 1] - a[:, 9]
    assert 0.5e-3 < np.std(noise) < 2e-3                          # alpha1 noisy with std 1e-3
    _, c = _run(PlantParameters(**{**RIG, "noise_seed": 6.0}))
    assert not np.array_equal(a[:, 1], c[:, 1])
    # filtered hub velocity lags but follows the true one
    assert abs(a[-1, 4] - a[-1, 12]) < 0.2 * abs(a[-1, 12]) + 1e-3


def test_velocity_filter_differentiates_a_ramp():
    f = VelocityFilter(2 * math.pi * 40, 0.9)
    state, dt = (0.0, 0.0), 1e-3
    for k in range(1, 500):
        state = f.step(state, 2.0 * k * dt, dt)
    assert abs(state[1] - 2.0) < 0.02     # sampled at step ends: a 0.5 % staircase ripple bias


def test_snapshot_restores_sensor_state_bit_exactly():
    plant, _ = _run(PlantParameters(**RIG), n=50)
    snap = plant.get_state()
    plant.step(1.0, 1.0, 1e-3)
    after = plant.measured_state
    plant.set_state(snap)
    plant.step(1.0, 1.0, 1e-3)
    assert plant.measured_state == after


def test_coulomb_friction_slows_the_hub():
    free, _ = _run(PlantParameters())
    rubbing, _ = _run(PlantParameters(coulomb_friction1=0.5))
    assert abs(rubbing.state[4]) < abs(free.state[4])


def _reference_measurements(params, states, dts):
    """The sensor models written out plainly (quantise, one PCG64 pair per update,
    VelocityFilter.step per filter): what the inlined Sensors.update must reproduce."""
    from ftlm_plant.sensors import Sensors

    res = (encoder_resolution(params.encoder_lines, params.gear_ratio1),
           encoder_resolution(params.encoder_lines, params.gear_ratio2))
    rng = np.random.Generator(np.random.PCG64(int(params.noise_seed)))
    enc = VelocityFilter(params.encoder_velocity_cutoff, params.velocity_filter_damping)
    dfl = VelocityFilter(params.deflection_velocity_cutoff, params.velocity_filter_damping)

    def positions(x):
        w = rng.standard_normal(2)
        return (quantise(x[0], res[0]), x[1] + params.deflection_noise_std1 * float(w[0]),
                quantise(x[2], res[1]), x[3] + params.deflection_noise_std2 * float(w[1]))

    filters = [(p, 0.0) for p in positions(states[0])]
    out = []
    for x, dt in zip(states[1:], dts):
        pos = positions(x)
        filters = [(enc if k in (0, 2) else dfl).step(filters[k], pos[k], dt) for k in range(4)]
        out.append(pos + (filters[0][1], filters[1][1], filters[2][1], filters[3][1]))
    sensors = Sensors(params)
    sensors.reset(states[0])
    got = []
    for x, dt in zip(states[1:], dts):
        sensors.update(x, dt)
        got.append(sensors.measured)
    return out, got


def test_inlined_update_gives_the_plain_models_floats():
    params = PlantParameters(**RIG)
    rng = np.random.default_rng(4)
    states = [tuple(v) for v in rng.normal(0.0, 0.3, size=(400, 8))]
    # a master's dt jitters in the last bits, and a real change (the clipped last step) happens
    dts = [1e-3 * (1.0 + 1e-13 * rng.standard_normal()) for _ in range(398)] + [4e-4]
    expected, got = _reference_measurements(params, states, dts)
    assert got == expected
