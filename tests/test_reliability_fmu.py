"""Reliability of our FMUs under bad input and misuse (docs/reliability.md, section 1).

Extends tests/test_fmu_plant.py and tests/test_fmu_controllers.py (non-finite
inputs, invalid parameters, bad step sizes, doStep before initialization,
state round trips), which are not repeated here.

pythonfmu 0.7.0 can return only OK or fmi2Discard from doStep and nothing but
OK from the other calls (an exception would be fmi2Fatal and crash the host
later, see fmu_src/adapter_core.py), so "refused" below means: status Discard
from doStep, or status OK with a log message at status Error naming the
problem and the call ignored. The native C plant returns fmi2Error.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException

from fmu_tools import OpenedFMU

DT = 1e-3
PLANT_OUT = ["theta1", "theta2", "alpha1", "alpha2", "dtheta1", "dtheta2", "tau1_applied", "tau2_applied"]
ERROR = 3


def _errors(fmu):
    return [text for status, text in fmu.messages if status >= ERROR]


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.fixture(scope="module")
def plant(built_fmu):
    path = built_fmu("FTLMPlant")
    return path, extract(path)   # one extraction for every instance of this module


def _open(plant, **kw):
    return OpenedFMU(plant[0], unzip_dir=plant[1], **kw)


def _torque(k):
    # beyond the deadzone (|tau| > 1), slowly varying: the arm moves
    return 2.5 * math.sin(0.7 * k * DT * 50), 1.8 * math.cos(0.9 * k * DT * 50)


def _run(fmu, n, step=DT, start=0.0):
    vr_in = [fmu.vr["tau1"], fmu.vr["tau2"]]
    vr_out = [fmu.vr[n] for n in PLANT_OUT]
    rows = []
    for k in range(n):
        fmu.slave.setReal(vr_in, list(_torque(k)))
        fmu.slave.doStep(start + k * step, step)
        rows.append(fmu.slave.getReal(vr_out))
    return np.array(rows)


# -- huge inputs and parameters ------------------------------------------------------------
def test_huge_finite_torques_saturate_when_saturation_is_on(plant):
    """1e308 on both inputs (their sum overflows to inf: the fast finiteness check must
    not blame a finite input). With the saturation model on, the applied torque is the limit."""
    fmu = _open(plant)
    try:
        fmu.initialize({"saturation_enabled": True})
        fmu.slave.setReal([fmu.vr["tau1"], fmu.vr["tau2"]], [1e308, -1e308])
        fmu.slave.doStep(0.0, DT)
        tau1, tau2 = fmu.get("tau1_applied", "tau2_applied")
        # saturated at tau_max, then through the deadzone (b_r1 = 1, b_l2 = -1)
        assert (tau1, tau2) == pytest.approx((8.3895 - 1.0, -1.044 + 1.0))
        assert all(map(math.isfinite, fmu.get(*PLANT_OUT))) and not _errors(fmu)
    finally:
        fmu.close()


def test_huge_torques_without_saturation_diverge_and_are_refused(plant):
    fmu = _open(plant)
    try:
        fmu.initialize()
        before = fmu.get(*PLANT_OUT)
        fmu.slave.setReal([fmu.vr["tau1"], fmu.vr["tau2"]], [1e308, 1e308])
        with pytest.raises(FMICallException) as raised:
            fmu.slave.doStep(0.0, DT)
        assert raised.value.status == 2   # fmi2Discard
        assert "diverged" in _errors(fmu)[-1] and "t = 0.0" in _errors(fmu)[-1]
        assert fmu.get(*PLANT_OUT) == before   # outputs not overwritten with NaN
    finally:
        fmu.close()


@pytest.mark.parametrize("name, value", [("m_payload", 1e300), ("Ks1", 1e300), ("B1", 1e300),
                                         ("L1", 1e300), ("J_hub1", 1e-300), ("tau_max1", 1e308),
                                         ("theta1_0", 1e300)])
def test_huge_parameter_is_refused_or_gives_finite_outputs(plant, name, value):
    """Never an OK step with a non-finite output: either initialization logs the
    parameter as invalid, or every step is OK with finite outputs, or the step is
    refused (fmi2Discard) with 'diverged' in the log."""
    fmu = _open(plant)
    try:
        fmu.initialize({name: value})
        for k in range(20):
            fmu.slave.setReal([fmu.vr["tau1"], fmu.vr["tau2"]], list(_torque(k)))
            try:
                fmu.slave.doStep(k * DT, DT)
            except FMICallException as e:
                assert e.status == 2
                text = _errors(fmu)[-1]
                assert "diverged" in text or (f"{name} = {value!r}" in text and "invalid parameter" in text), text
                break
            assert all(map(math.isfinite, fmu.get(*PLANT_OUT))), (name, k)
    finally:
        fmu.close()


@pytest.mark.parametrize("step", [1e300, math.inf, -math.inf, 5e-324])
def test_extreme_step_sizes(plant, step):
    """inf/-inf are refused by name; 1e300 diverges and is refused; the smallest
    subnormal step is a valid (tiny) step."""
    fmu = _open(plant)
    try:
        fmu.initialize()
        fmu.set("tau1", 2.0)
        if step == 5e-324:
            fmu.slave.doStep(0.0, step)
            assert all(map(math.isfinite, fmu.get(*PLANT_OUT))) and not _errors(fmu)
            return
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, step)
        assert ("step size" in _errors(fmu)[-1]) if math.isinf(step) else ("diverged" in _errors(fmu)[-1])
    finally:
        fmu.close()


# -- calls out of order --------------------------------------------------------------------
def test_calls_after_terminate_are_refused_naming_the_call(plant):
    fmu = _open(plant)
    try:
        fmu.initialize()
        _run(fmu, 5)
        last = fmu.get(*PLANT_OUT)
        fmu.slave.terminate()
        fmu.slave.setReal([fmu.vr["tau1"]], [3.0])          # FMI: not allowed after terminate
        assert "fmi2SetReal: tau1: called after fmi2Terminate: nothing set" in _errors(fmu)[-1]
        with pytest.raises(FMICallException) as raised:
            fmu.slave.doStep(5 * DT, DT)
        assert raised.value.status == 2 and "after fmi2Terminate" in _errors(fmu)[-1]
        assert fmu.get(*PLANT_OUT) == last                  # getReal after terminate: allowed
        assert fmu.get("tau1") == [_torque(4)[0]]            # the refused setReal changed nothing
    finally:
        fmu.slave.freeInstance()


def test_do_step_in_initialization_mode_is_refused(plant):
    fmu = _open(plant)
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, DT)
        assert "before initialization" in _errors(fmu)[-1]
        fmu.slave.exitInitializationMode()                 # and the instance still works afterwards
        fmu.slave.doStep(0.0, DT)
    finally:
        fmu.close()


def test_get_real_before_initialization_returns_start_values(plant):
    """Documented behaviour: pythonfmu passes it through; the values are the start values."""
    fmu = _open(plant)
    try:
        assert fmu.get("theta1", "tau1_applied") == [0.0, 0.0]
        assert fmu.get("Ks1") == [22.0]
    finally:
        fmu.slave.freeInstance()


def test_unknown_value_references_are_logged_not_fatal(plant):
    """A host bug (value reference out of range) must not become an exception (= fmi2Fatal)."""
    fmu = _open(plant)
    try:
        fmu.initialize()
        fmu.slave.setReal([99999], [1.0])
        assert "fmi2SetReal: unknown value reference 99999: nothing set" in _errors(fmu)[-1]
        value = fmu.slave.getReal([99999])
        assert math.isnan(value[0]) and "fmi2GetReal: unknown value reference 99999: call ignored" in _errors(fmu)[-1]
        _run(fmu, 3)                                         # the instance is unharmed
    finally:
        fmu.close()


def test_native_plant_out_of_order_calls_return_error(built_products):
    """The C plant enforces the FMI state machine itself and returns fmi2Error."""
    path = built_products["FTLMPlantNative"]
    fmu = OpenedFMU(path)
    try:
        with pytest.raises(FMICallException) as raised:
            fmu.slave.doStep(0.0, DT)
        assert raised.value.status == ERROR and _errors(fmu)
    finally:
        fmu.slave.freeInstance()
    fmu = OpenedFMU(path)
    try:
        fmu.initialize()
        with pytest.raises(FMICallException) as raised:
            fmu.slave.doStep(0.0, 0.0)
        assert raised.value.status == ERROR and _errors(fmu)
    finally:
        fmu.slave.freeInstance()


# -- reset and rerun -----------------------------------------------------------------------
@pytest.mark.parametrize("start", [{}, {"m_payload": 0.2, "theta1_0": 0.1, "substeps": 2}])
def test_reset_then_rerun_reproduces_the_first_run_bit_for_bit(plant, start):
    fmu = _open(plant)
    try:
        fmu.initialize(start)
        first = _run(fmu, 300)
        fmu.slave.terminate()
        fmu.slave.reset()
        fmu.initialize(start)
        second = _run(fmu, 300)
        assert np.array_equal(first, second) and np.isfinite(first).all()
        assert np.abs(first[:, 0]).max() > 1e-3               # the arm did move
    finally:
        fmu.close()


def test_reset_after_a_refused_step_recovers(plant):
    """A diverged instance (state NaN: every later step refused) is usable again after fmi2Reset."""
    fmu = _open(plant)
    try:
        fmu.initialize()
        reference = _run(fmu, 50)
        fmu.slave.reset()
        fmu.initialize()
        fmu.set("tau1", 1e308)
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, DT)
        with pytest.raises(FMICallException):               # still diverged: refused again
            fmu.slave.doStep(0.0, DT)
        fmu.slave.reset()
        fmu.initialize()
        assert np.array_equal(_run(fmu, 50), reference)
    finally:
        fmu.close()


# -- memory --------------------------------------------------------------------------------
# RSS tolerance: the FMU instance's Python objects are freed, but the allocator keeps
# some pages and pythonfmu keeps a few kB per instance; 10 warm-up instances first, then
# 40 more may add at most 8 MB (measured: about 1.2 MB on Linux x86-64, Python 3.11).
INSTANCE_TOLERANCE = 8 * 1024 ** 2


@pytest.mark.parametrize("model", ["FTLMPlant", "FixedTimeController"])
def test_50_instances_created_and_freed_without_growing_memory(built_fmu, model):
    path = built_fmu(model)
    unzip = extract(path)
    rss = []
    for i in range(50):
        fmu = OpenedFMU(path, f"i{i}", unzip_dir=unzip)
        fmu.initialize()
        for k in range(10):
            fmu.slave.doStep(k * DT, DT)
        fmu.close()
        if i == 9 or i == 49:
            rss.append(_rss_bytes())
    assert rss[1] - rss[0] < INSTANCE_TOLERANCE, f"RSS grew by {(rss[1] - rss[0]) / 1e6:.1f} MB"


# One hour of simulated time, plant FMU alone, at a communication step of 1 s with
# 40 RK4 substeps (internal 25 ms; the default hub-2 damping B2 = 1.5 needs < 5.6 ms with
# RK4, so B2 = 0.15 here, which keeps the run at about 1.5 s); 3600 doSteps.
# The closed loop at 1 ms for an hour (3.6 M steps, about an hour of wall time) is
# bench/bench_long_run.py. Tolerance: 4 MB between the 10th and the 60th simulated minute.
LONG_RUN_TOLERANCE = 4 * 1024 ** 2


def test_one_hour_simulated_plant_run_has_stable_memory_and_finite_state(plant):
    fmu = _open(plant)
    try:
        fmu.initialize({"substeps": 40, "B2": 0.15})
        vr_in = [fmu.vr["tau1"], fmu.vr["tau2"]]
        vr_out = [fmu.vr[n] for n in PLANT_OUT]
        rss, peak = {}, 0.0
        for k in range(3600):
            fmu.slave.setReal(vr_in, [2.5 * math.sin(0.01 * k), 1.5 * math.cos(0.013 * k)])
            fmu.slave.doStep(float(k), 1.0)
            y = fmu.slave.getReal(vr_out)
            peak = max(peak, abs(y[0]))
            if k in (600, 3599):
                rss[k] = _rss_bytes()
        assert all(map(math.isfinite, y)) and peak > 1e-3 and not _errors(fmu)
        assert rss[3599] - rss[600] < LONG_RUN_TOLERANCE, f"RSS grew by {(rss[3599] - rss[600]) / 1e6:.1f} MB"
    finally:
        fmu.close()
