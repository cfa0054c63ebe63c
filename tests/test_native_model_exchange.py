"""Model Exchange of the native plant (FMI 2.0 and 3.0, in the same FMU as co-simulation):
its declaration, its derivatives (the co-simulation stepper's accelerations, deadzone and
saturation), fmpy's CVode runs against the co-simulation runs over 20 s on a torque table,
and its refusals."""
from __future__ import annotations

import ctypes
import math
import random

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

from ftlm_cosim import fmu_log
from ftlm_native.models import PLANT_STATES

STATE_NAMES = [s for s, _ in PLANT_STATES]
DERIVATIVE_NAMES = [d for _, d in PLANT_STATES]
ANGLES = ("theta1_true", "theta2_true", "alpha1_true", "alpha2_true")

# Piecewise-constant torques whose jumps fall on communication points (1 ms): in and out of the
# deadzone (|tau| <= 1 N.m gives no torque), both signs, and tau1 = 10 N.m beyond tau_max1.
TORQUE_TABLE = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 2.5, 1.4), (4.0, 2.5, 1.4), (4.0, -2.0, -1.3),
                (8.0, -2.0, -1.3), (8.0, 0.6, 0.5), (12.0, 0.6, 0.5), (12.0, 10.0, 2.0), (16.0, 10.0, 2.0),
                (16.0, 0.0, -0.2), (20.0, 0.0, -0.2)]

# What CVode at relative tolerance 1e-10 and the co-simulation RK4 at 1 ms may differ by on the
# angles over 20 s: measured 4.6e-7 rad (theta2, alpha2; 1.6e-9 on theta1), the RK4's own
# truncation error: it falls about 16-fold with each halving of the RK4 step (substeps 2, 4:
# 2.3e-8, 1.3e-9 rad), as an O(h^4) error does, which a difference in the model would not.
ANGLE_TOLERANCE = 1e-6   # rad; the angles move by up to 9 rad (theta1), the deflections by 0.2 rad


@pytest.fixture(scope="module")
def plants(built_products):
    from ftlm_native.build import c_compiler

    if not c_compiler():
        pytest.skip("no C compiler: the native FMUs cannot be built on this machine")
    return {2: built_products["FTLMPlantNative"], 3: built_products["fmi3:FTLMPlantNative"]}


def _torques():
    return np.array(TORQUE_TABLE, dtype=[("time", float), ("tau1", float), ("tau2", float)])


def _run(path, fmi_type, start_values=None, rtol=1e-10):
    outputs = [*ANGLES, "tau1_applied", "tau2_applied"]
    kwargs = dict(solver="CVode", relative_tolerance=rtol) if fmi_type == "ModelExchange" else {}
    result = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=20.0, output_interval=1e-3, input=_torques(),
                          output=outputs, start_values=start_values or {}, **kwargs)
    if fmi_type == "ModelExchange":
        # fmpy records an input event's time twice (before and after it): keep the row after
        _, last = np.unique(result["time"][::-1], return_index=True)
        result = result[np.sort(len(result) - 1 - last)]
    return result


@pytest.mark.parametrize("fmi", [2, 3])
def test_model_exchange_is_declared_beside_co_simulation(plants, fmi):
    md = read_model_description(str(plants[fmi]))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "FTLMPlantNative"
    variables = {v.name: v for v in md.modelVariables}
    # the states, in ModelState.x order, each with its derivative and a unit
    assert [d.variable.name for d in md.derivatives] == DERIVATIVE_NAMES
    assert [d.variable.derivative.name for d in md.derivatives] == STATE_NAMES
    units = {"rad": "rad/s", "rad/s": "rad/s2"}
    for state, derivative in PLANT_STATES:
        assert variables[derivative].unit == units[variables[state].unit], derivative
    assert md.numberOfEventIndicators in (None, 0)
    # tau_applied follows its own input only; the state outputs follow no input
    outputs = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert outputs["tau1_applied"] == ["tau1"] and outputs["tau2_applied"] == ["tau2"]
    assert outputs["theta1"] == ["theta1_true"] and outputs["tip_x"] == sorted(ANGLES)
    accelerations = {u.variable.name: {d.name for d in u.dependencies} for u in md.derivatives}
    assert accelerations["ddtheta1"] == set(STATE_NAMES[1:]) | {"tau1", "tau2"}
    assert accelerations["dtheta1_true"] == {"dtheta1_true"}


@pytest.mark.parametrize("fmi, saturation", [(2, False), (2, True), (3, False)])
def test_cvode_model_exchange_run_matches_the_co_simulation_run_over_20_s(plants, fmi, saturation):
    start = {"saturation_enabled": True} if saturation else {}
    cs = _run(plants[fmi], "CoSimulation", start)
    me = _run(plants[fmi], "ModelExchange", start)
    assert len(cs) == len(me) == 20_001 and np.array_equal(cs["time"], me["time"])
    for name in ANGLES:
        gap = np.abs(cs[name] - me[name]).max()
        assert gap < ANGLE_TOLERANCE, f"{name}: max |CS - ME| = {gap:.3g} rad"
    assert np.abs(cs["theta1_true"]).max() > 1.0 and np.abs(cs["alpha1_true"]).max() > 0.05   # it moved
    # the same deadzone and saturation: the torque of each interval, in CS read at its end
    # (the torque held over the last step), in ME at its start (the current input's)
    limit = 8.3895 - 1.0 if saturation else 10.0 - 1.0
    assert np.isclose(me["tau1_applied"].max(), limit) and np.isclose(cs["tau1_applied"].max(), limit)
    assert np.array_equal(cs["tau1_applied"][1:], me["tau1_applied"][:-1])
    assert np.array_equal(cs["tau2_applied"][1:], me["tau2_applied"][:-1])


def test_the_gap_to_model_exchange_is_the_rk4_step_error(plants):
    """The co-simulation RK4 with 4 substeps (h/4) comes 100 times closer to CVode: the gap is
    the RK4's O(h^4) error, not a difference between the two interfaces' equations."""
    me = _run(plants[2], "ModelExchange")
    coarse, fine = (_run(plants[2], "CoSimulation", {"substeps": n}) for n in (1, 4))
    for name in ("theta2_true", "alpha2_true"):
        assert np.abs(fine[name] - me[name]).max() < np.abs(coarse[name] - me[name]).max() / 100, name


class _Model:
    """An FMI 2.0 Model Exchange instance of the native plant through fmpy, its log captured."""

    def __init__(self, path):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Model

        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        self._callbacks, self._key = fmu_log.callbacks(lambda status, message: self.messages.append(message))
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="plant")
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def set(self, **values):
        for name, value in values.items():
            setter = self.fmu.setBoolean if name == "saturation_enabled" else self.fmu.setReal
            setter([self.vr[name]], [value])

    def start(self):
        self.fmu.exitInitializationMode()
        self.fmu.newDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def derivatives(self, x):
        n = len(x)
        self.fmu.setContinuousStates((ctypes.c_double * n)(*x), n)
        dx = (ctypes.c_double * n)()
        self.fmu.getDerivatives(dx, n)
        return list(dx)

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        fmu_log.release(self._key)


@pytest.fixture
def model(plants):
    opened = _Model(plants[2])
    yield opened
    opened.close()


def test_derivatives_are_the_python_plants_accelerations_bit_for_bit(model):
    """x' = (q', q'') with q'' of ftlm_plant (make_fast_accelerations, applied_torque): the same
    function the co-simulation RK4 calls, so the same floats, at random states and torques."""
    from ftlm_plant import PlantParameters
    from ftlm_plant.actuator import applied_torque
    from ftlm_plant.dynamics import make_fast_accelerations, model_constants

    params = PlantParameters(saturation_enabled=True)
    accelerations = make_fast_accelerations(model_constants(params))
    model.set(saturation_enabled=True)
    model.start()
    rng = random.Random(7)
    for _ in range(50):
        x = [rng.uniform(-2.0, 2.0) for _ in range(8)]
        tau = [rng.uniform(-12.0, 12.0), rng.uniform(-3.0, 3.0)]
        model.set(tau1=tau[0], tau2=tau[1])
        u = [applied_torque(tau[j], getattr(params, f"b_r{j + 1}"), getattr(params, f"b_l{j + 1}"),
                            getattr(params, f"dz_slope{j + 1}"), True, getattr(params, f"tau_max{j + 1}"))
             for j in range(2)]
        expected = x[4:] + list(accelerations(*x[1:], *u))
        assert model.derivatives(x) == expected
        got = model.fmu.getReal([model.vr[n] for n in ("ddtheta1", "tau1_applied", "theta2", "tip_x")])
        assert got[:3] == [expected[4], u[0], x[2]]
        phi1 = x[0] + x[1]
        assert got[3] == params.L1 * math.cos(phi1) + params.L2 * math.cos(phi1 + x[2] + x[3])


def test_a_non_finite_input_or_state_is_refused_naming_it(plants):
    for bad, call in (("tau2", "fmi2GetDerivatives: non-finite input tau2 = nan"),
                      ("state", "fmi2SetContinuousStates: non-finite continuous state dalpha1_true = inf")):
        model = _Model(plants[2])
        try:
            model.start()
            with pytest.raises(FMICallException) as raised:
                if bad == "tau2":
                    model.set(tau2=math.nan)
                    model.derivatives([0.0] * 8)
                else:
                    model.derivatives([0.0] * 5 + [math.inf, 0.0, 0.0])
            assert raised.value.status == 3   # fmi2Error
            assert any(call in m for m in model.messages), model.messages
        finally:
            model.close()


def test_model_exchange_refuses_the_sampled_sensor_models_naming_the_parameter(plants):
    model = _Model(plants[2])
    try:
        model.set(deflection_noise_std2=1e-4)
        with pytest.raises(FMICallException):
            model.fmu.exitInitializationMode()
        assert any("fmi2ExitInitializationMode: Model Exchange: deflection_noise_std2 = 0.0001: the sensor models "
                   "are sampled at the communication steps (co-simulation only)" in m for m in model.messages)
    finally:
        model.close()


def test_co_simulation_reports_the_torque_held_over_the_last_step_as_the_python_twin(plants, built_products):
    """In co-simulation tau_applied is the torque held over the last step (the declared
    dependency on tau is Model Exchange's, conservative here): a get between a set and a step
    answers as the pythonfmu FTLMPlant does, the held torque; the step applies the new one."""
    from fmu_tools import OpenedFMU

    answers = {}
    for name, path in (("native", plants[2]), ("python", built_products["FTLMPlant"])):
        fmu = OpenedFMU(str(path))
        try:
            fmu.initialize()
            seen = [fmu.get("tau1_applied", "tau2_applied")]
            fmu.set("tau1", 3.0)
            fmu.set("tau2", -1.5)
            seen.append(fmu.get("tau1_applied", "tau2_applied"))
            fmu.slave.doStep(0.0, 1e-3)
            seen.append(fmu.get("tau1_applied", "tau2_applied", "theta1"))
            answers[name] = seen
            if name == "native":
                with pytest.raises(FMICallException):
                    fmu.slave.setReal([fmu.vr["ddtheta1"]], [1.0])
                assert "ddtheta1 is a local variable (calculated, it cannot be set): nothing set" in fmu.log_text()
        finally:
            fmu.close()
    assert answers["native"][:2] == [[0.0, 0.0], [0.0, 0.0]]
    assert answers["native"][2][:2] == [2.0, -0.5] and answers["native"][2][2] > 0.0
    assert answers["native"] == answers["python"]
