"""The compiled stepping loop's guards: every status outside the FMI range is an error, and the
step count follows the clock t_k = t0 + k h (docs/ssp.md, "The master algorithm").

Faults are injected at the FMI boundary as in tests/test_reliability_master.py: a component's raw
FMI function (the pointer the compiled loop calls) is replaced by a C callback of its prototype.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm_cosim.master import Simulation, experiment
from ftlm_io.errors import FtlmError
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401


def chain(tmp_path, fmus, start="0", stop="1.0"):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0, "ramp.b": 0.0, "gain.k": 2.0})})
    ssd = chain_ssd(system_binding=binding, stop=stop).replace('startTime="0"', f'startTime="{start}"')
    return make_ssp(tmp_path / "chain.ssp", ssd, files)


def _returning(comp, attribute, status, at_call):
    """comp's raw FMI function ``attribute`` returns ``status`` from its ``at_call``-th call on."""
    from ftlm_cosim.stepping import FMI2_DO_STEP, FMI2_GET_REAL

    real = getattr(comp, attribute)
    calls = [0]

    def count():
        calls[0] += 1
        return calls[0] >= at_call

    if attribute == "do_step":
        wrapped = FMI2_DO_STEP(lambda c, t, h, flag: status if count() else real(c, t, h, flag))
    else:   # fmi2GetReal and fmi2SetReal have one C signature
        wrapped = FMI2_GET_REAL(lambda c, vr, n, values: status if count() else real(c, vr, n, values))
    setattr(comp, attribute, wrapped)


@pytest.mark.parametrize("status", [-1, -2147483648, 6, 7, 2147483647])
@pytest.mark.parametrize("component, function, attribute", [
    ("integ", "fmi2DoStep", "do_step"), ("gain", "fmi2GetReal", "get_real"), ("integ", "fmi2SetReal", "set_real")])
@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_status_outside_the_fmi2_range_is_an_error(tmp_path, test_fmus, status, component, function, attribute,
                                                   coupling):
    """A negative status (or one above fmi2Pending) is not success: the run stops at that call
    and the error names the component, the call and the value."""
    out = tmp_path / "r.csv"
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        _returning(sim._by_name[component], attribute, status, at_call=31)
        with pytest.raises(FtlmError) as raised:
            sim.run(stop_time=1.0, step_size=0.01, output=out, coupling=coupling)
    assert str(raised.value).startswith(f"component {component}: {function} returned illegal status {status} at t = ")
    assert not out.exists()
    rows = read_csv(tmp_path / "r.ftlm-partial.csv")
    assert 25 <= len(rows) <= 31   # the rows before the failing call, not all 101


@pytest.mark.parametrize("method, function", [("exitInitializationMode", "fmi2ExitInitializationMode"),
                                              ("enterInitializationMode", "fmi2EnterInitializationMode")])
def test_illegal_status_of_an_initialization_call_is_an_error(tmp_path, test_fmus, method, function):
    """fmpy raises only for a status above warning; a negative one it returns is an error too."""
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        comp = sim._by_name["gain"]
        setattr(comp.fmu, method, lambda: -3)
        with pytest.raises(FtlmError, match=f"component gain: {function} returned illegal status -3 at t = 0 s"):
            sim.run(stop_time=0.1, step_size=0.01)
        assert comp.failed == 3   # treated as fmi2Error: the next run resets it first


def test_fmi3_status_range_is_0_to_4(tmp_path):
    """fmi3Status ends at fmi3Fatal (4): 5, which is fmi2Pending in FMI 2.0, is illegal there."""
    from ftlm_cosim.master import _status_label

    assert _status_label(5, 2) == "pending" and _status_label(5, 3) == "illegal status 5"
    assert _status_label(4, 3) == "fatal" and _status_label(-1, 3) == "illegal status -1"
    assert _status_label(-1, 2) == "illegal status -1" and _status_label(6, 2) == "illegal status 6"


def _clock(t0, h, k):
    return t0 + k * h


@pytest.mark.parametrize("t0, t_end, h, expected", [
    (1000.0, 1000.03691, 1e-5, 3691),       # large t0: the span t_end - t0 is 3691.0000000003 steps
    (0.0, 20.0, 1e-3, 20000),
    (0.0, 1.0, 0.1, 10),                    # 1.0 / 0.1 = 10 exactly, 0.1 * 10 rounds to 1.0
    (0.0, 0.3, 0.1, 3),                     # 0.3 / 0.1 = 2.9999999999999996
    (0.0, 0.7, 0.1, 7),                     # 0.7 / 0.1 = 6.999999999999999
    (0.0, 1.05, 0.1, 11),                   # not a multiple: a short last step (0.05)
    (0.0, 1.0 + 1e-13, 0.1, 10),            # within rounding of a multiple: no 1e-13 s step
    (1e6, 1e6 + 1.0, 1e-3, 1000),
    (-5.0, 5.0, 0.01, 1000),
    (0.0, 1e-3, 1e-3, 1),
    (0.0, 0.5e-3, 1e-3, 1),                 # shorter than one step: one short step
    (12345.678, 12345.678 + 20.0, 1e-4, 200000),
])
def test_step_count_ends_on_the_stop_time(t0, t_end, h, expected):
    from ftlm_cosim.master import step_count

    n = step_count(t0, t_end, h)
    assert n == expected
    # the clock: every step positive, the last one not a rounding residue
    times = [_clock(t0, h, k) for k in range(n)] + [t_end]
    steps = np.diff(times)
    assert (steps > 0).all()
    assert steps[-1] > h * 1e-6


def test_step_count_on_random_spans():
    """Random starts (up to 1e6), steps and stops: the count is the first k whose t_k reaches the
    stop time within rounding, so no step is of size 0 and none is shorter than the rounding."""
    from ftlm_cosim.master import step_count

    rng = np.random.default_rng(7)
    for _ in range(3000):
        t0 = float(rng.choice([0.0, 1.0, 1000.0, 1e6, -1e3])) * float(rng.uniform(0.5, 2))
        h = float(10.0 ** rng.uniform(-5, -1))
        k = int(rng.integers(1, 5000))
        t_end = t0 + k * h if rng.random() < 0.5 else t0 + (k + float(rng.uniform(0.01, 0.99))) * h
        n = step_count(t0, t_end, h)
        tol = 4 * math.ulp(max(abs(t0), abs(t_end))) + h * 1e-9
        assert _clock(t0, h, n - 1) < t_end - tol, (t0, t_end, h, n)
        assert n == 1 or _clock(t0, h, n) >= t_end - tol, (t0, t_end, h, n)
        assert abs(n - (t_end - t0) / h) <= 1.0 + 1e-6, (t0, t_end, h, n)


def test_step_below_the_clock_resolution_is_refused():
    """At t0 = 1e6 a step of 1e-11 s is below the spacing of doubles (1.2e-10): every t_k would be
    t0; refused with one line instead of zero-size steps."""
    class Pkg:
        start_time, stop_time, step_size = 1e6, 1e6 + 1e-9, None

    with pytest.raises(FtlmError, match=r"step size 1e-11 s is below the resolution of the clock"):
        experiment(Pkg, step_size=1e-11)


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_run_at_start_time_1000_ends_on_the_stop_time(tmp_path, test_fmus, coupling):
    """startTime 1000, stopTime 1000.03691, h = 1e-5: 3691 steps, the last row at the stop time
    (it used to make a 3692nd step of size 0.0, which an FMU may refuse)."""
    from ftlm_cosim.stepping import FMI2_DO_STEP

    ssp = chain(tmp_path, test_fmus, start="1000", stop="1000.03691")
    with Simulation(ssp) as sim:
        sizes = []
        real = sim._by_name["integ"].do_step

        def recording(c, t, h, flag):
            sizes.append(h)
            return real(c, t, h, flag)
        sim._by_name["integ"].do_step = FMI2_DO_STEP(recording)
        r = sim.run(step_size=1e-5, coupling=coupling)
    assert r.steps == 3691 and r.rows == 3692
    assert r.data[0, 0] == 1000.0 and r.data[-1, 0] == 1000.03691
    assert len(sizes) == 3691 and min(sizes) > 0.9e-5
