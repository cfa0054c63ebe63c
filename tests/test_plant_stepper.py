"""The Plant stepper: energy conservation, free-vibration frequency,
bit-exact state round trip, reset, step validation."""

import math
import pickle

import numpy as np
import pytest
from scipy.linalg import eigh

from ftlm_plant import Plant, PlantParameters, PlantSnapshot
from ftlm_plant.dynamics import linearisation, model_constants

UNDAMPED = dict(B1=0.0, B2=0.0, B_link1=0.0, B_link2=0.0)
DT = 1e-3


@pytest.mark.parametrize("payload", [0.0, 0.2])
def test_energy_conserved_without_damping_and_inputs(payload):
    """Large motion (the elbow rotates several turns, so h cos(psi) sweeps
    its whole range): relative drift of T + V < 1e-6 over 10 s at 1 ms with
    the default substeps."""
    p = PlantParameters(**UNDAMPED, m_payload=payload, alpha1_0=0.05,
                        alpha2_0=-0.1, dtheta1_0=1.0, dtheta2_0=20.0)
    plant = Plant(p)
    assert plant.parameters.substeps == PlantParameters().substeps
    e0 = sum(plant.energy())
    worst = 0.0
    psi_seen = []
    for k in range(10_000):
        plant.step(0.0, 0.0, DT)        # 0 is inside the deadzone anyway
        if k % 10 == 0:
            worst = max(worst, abs(sum(plant.energy()) - e0) / e0)
            psi_seen.append(plant.state[2] + plant.state[3])
    assert plant.applied_torques == (0.0, 0.0)
    assert np.ptp(psi_seen) > 2 * math.pi
    assert worst < 1e-6


def _zero_crossing_period(signal, dt):
    s = np.asarray(signal)
    idx = np.nonzero(np.signbit(s[:-1]) != np.signbit(s[1:]))[0]
    times = idx * dt + dt * s[idx] / (s[idx] - s[idx + 1])   # interpolate
    assert len(times) > 20
    return 2.0 * (times[-1] - times[0]) / (len(times) - 1)


@pytest.mark.parametrize("mode", [0, 1])
def test_free_vibration_frequency_equals_linearised(mode):
    """Hubs free (no torque, no damping).  The initial state is the mode
    shape of flexible mode `mode` of K v = w^2 M0 v, scaled to 1 mrad of
    deflection, zero velocity; the simulated period of the dominant
    deflection (zero crossings over 10 s) matches 2 pi / w within 0.5 %."""
    p = PlantParameters(**UNDAMPED)
    m0, k = linearisation(model_constants(p))
    w2, vectors = eigh(k, m0)
    order = np.argsort(w2)
    w = math.sqrt(w2[order[2 + mode]])
    shape = vectors[:, order[2 + mode]]
    shape = 1e-3 * shape / np.max(np.abs(shape[[1, 3]]))
    p = p.replace(theta1_0=shape[0], alpha1_0=shape[1], theta2_0=shape[2],
                  alpha2_0=shape[3])
    plant = Plant(p)
    dominant = 1 if abs(shape[1]) >= abs(shape[3]) else 3
    trace = []
    for _ in range(10_000):
        plant.step(0.0, 0.0, DT)
        trace.append(plant.state[dominant])
    period = _zero_crossing_period(trace, DT)
    assert period == pytest.approx(2 * math.pi / w, rel=5e-3)


def _torque_profile(k):
    t = k * DT
    return 6.0 * math.sin(3.0 * t) + 1.5, 2.0 * math.cos(7.0 * t)


def _run(plant, start, stop):
    out = []
    for k in range(start, stop):
        plant.step(*_torque_profile(k), DT)
        out.append(plant.state + plant.applied_torques + (plant.time,))
    return out


def test_get_set_state_round_trip_is_bit_exact():
    plant = Plant(PlantParameters(substeps=2, saturation_enabled=True))
    _run(plant, 0, 300)
    snapshot = plant.get_state()
    first = _run(plant, 300, 800)
    # the snapshot is a copy: stepping did not change it
    assert snapshot != plant.get_state()
    plant.set_state(snapshot)
    assert plant.get_state() == snapshot
    assert _run(plant, 300, 800) == first
    # also through pickle (FMU state serialisation) and a second Plant
    other = Plant(plant.parameters)
    other.set_state(pickle.loads(pickle.dumps(snapshot)))
    assert _run(other, 300, 800) == first


def test_reset_reproduces_first_run():
    p = PlantParameters(alpha1_0=0.01, dtheta2_0=-0.5, theta2_0=0.2)
    plant = Plant(p)
    assert plant.state == (0.0, 0.01, 0.2, 0.0, 0.0, 0.0, -0.5, 0.0)
    first = _run(plant, 0, 500)
    plant.reset()
    assert plant.time == 0.0 and plant.applied_torques == (0.0, 0.0)
    assert _run(plant, 0, 500) == first
    assert _run(Plant(p), 0, 500) == first


def test_substeps_converge():
    """RK4 with more substeps changes the result by a fourth-order
    amount (sanity check of the integrator and of the default)."""
    runs = {}
    for n in (1, 2, 64):
        runs[n] = np.array(_run(Plant(PlantParameters(substeps=n)), 0,
                                2000))[:, :8]
    e1 = np.max(np.abs(runs[1] - runs[64])[:, :4])
    e2 = np.max(np.abs(runs[2] - runs[64])[:, :4])
    assert e1 < 1e-5                      # rad, default substeps = 1
    assert 8 < e1 / e2 < 32               # about 2^4


def test_hub_torque_moves_hub_in_positive_direction():
    plant = Plant()
    for _ in range(200):
        plant.step(3.0, 0.0, DT)
    theta1, alpha1 = plant.state[:2]
    assert theta1 > 0          # counter-clockwise positive
    assert alpha1 < 0          # link 1 lags behind its hub


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.inf, math.nan])
def test_step_rejects_bad_dt(dt):
    with pytest.raises(ValueError, match="dt"):
        Plant().step(0.0, 0.0, dt)


def test_step_rejects_non_finite_torque():
    plant = Plant()
    with pytest.raises(ValueError, match="finite"):
        plant.step(math.nan, 0.0, DT)
    assert plant.time == 0.0


def test_snapshot_type_and_set_parameters_keeps_state():
    plant = Plant()
    plant.step(5.0, 5.0, DT)
    snap = plant.get_state()
    assert isinstance(snap, PlantSnapshot) and len(snap.state) == 8
    plant.set_parameters(plant.parameters.replace(Ks1=30.0))
    assert plant.get_state() == snap
    with pytest.raises(TypeError):
        plant.set_parameters({"Ks1": 1.0})
