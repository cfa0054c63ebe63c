"""The controller FMUs' sampled-data law (implicit f2 terms, computation delay) through our master."""
import numpy as np
import pytest

from ftlm_analysis import closed_loop
from ftlm_controller import FixedTimeGains, ReferenceGenerator, ReferenceParams, SampledData
from ftlm_controller.variants import make_fixed_time
from ftlm_cosim.master import simulate
from ftlm_io.atomic import partial_path
from ftlm_plant import Plant

# the sampled-data defaults on the paper's simulation case (the paper's sets select the law as written)
DEFAULT_SAMPLING = {f"controller.{name}": value for name, value in SampledData().as_dict().items()}
AS_WRITTEN = {f"controller.{name}": value for name, value in SampledData.as_written().as_dict().items()}
# 2^-10 s: t0 + k h (Gauss-Seidel) and the Jacobi coupling's nanosecond clock give the same t_k
# (h is not a whole number of nanoseconds, so both use t0 + k h); at 1 ms they differ in the last
# bit, and so would the floats, from the clock, not from the coupling
POWER_OF_TWO_STEP = 2.0 ** -10


def _run(ssp, stop, step, overrides, coupling):
    result = simulate(ssp, stop_time=stop, step_size=step, parameter_set="paper-simulation",
                      overrides=overrides, progress=False, coupling=coupling)
    return result, {name: i for i, name in enumerate(result.columns)}


@pytest.mark.parametrize("system", ["FTLM", "FTLM_native"])
def test_with_the_delay_gauss_seidel_and_jacobi_give_the_same_floats(built_products, system):
    gs, cols = _run(built_products[system], 20.0, POWER_OF_TWO_STEP, DEFAULT_SAMPLING, "gauss-seidel")
    jacobi, cols_j = _run(built_products[system], 20.0, POWER_OF_TWO_STEP, DEFAULT_SAMPLING, "jacobi")
    assert cols == cols_j and gs.data.shape == jacobi.data.shape == (20481, len(cols))
    assert np.array_equal(gs.data, jacobi.data)
    assert gs.data[0, cols["controller.tau1"]] == 0.0            # before the first step: parameters only
    assert np.abs(gs.data[:, cols["controller.tau1"]]).max() > 1.0
    # without the delay the couplings differ (the test can fail)
    gs0, _ = _run(built_products[system], 1.0, POWER_OF_TWO_STEP, AS_WRITTEN, "gauss-seidel")
    jacobi0, _ = _run(built_products[system], 1.0, POWER_OF_TWO_STEP, AS_WRITTEN, "jacobi")
    assert not np.array_equal(gs0.data[:, cols["controller.tau1"]], jacobi0.data[:, cols["controller.tau1"]])


@pytest.mark.parametrize("delay", [0, 1])
def test_master_reproduces_the_in_process_sampled_loop_bit_for_bit(built_products, delay):
    sampling = SampledData(computation_delay=delay)
    overrides = {f"controller.{k}": v for k, v in sampling.as_dict().items()}
    result, cols = _run(built_products["FTLM"], 1.0, 1e-3, overrides, "gauss-seidel")
    expected = closed_loop.simulate(make_fixed_time(FixedTimeGains(), sampling=sampling), Plant(),
                                    ReferenceGenerator(ReferenceParams.plain()), 1.0, 1e-3)
    for column, signal in (("controller.tau1", "tau1"), ("controller.tau2", "tau2"),
                           ("plant.theta2", "theta2")):
        assert np.array_equal(result.data[:, cols[column]], expected[signal]), column


@pytest.mark.parametrize("step", [1e-3, 2e-3, 4e-3])
@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_default_loop_completes_20_s_through_the_master(built_products, step, coupling):
    # barrier_guard 0 (paper-simulation): a barrier violation would refuse the step and stop the run
    result, cols = _run(built_products["FTLM_native"], 20.0, step, DEFAULT_SAMPLING, coupling)
    assert result.data[-1, cols["time"]] == pytest.approx(20.0)
    assert np.degrees(np.abs(result.data[:, cols["controller.f1_2"]]).max()) < 5.0


@pytest.mark.parametrize("system", ["FTLM", "FTLM_native"])
@pytest.mark.parametrize("sampling", [AS_WRITTEN, DEFAULT_SAMPLING], ids=["as-written", "default"])
def test_a_barrier_trip_stops_the_master_naming_it(built_products, tmp_path, system, sampling):
    """barrier_guard 0 tripped: the controller refuses the step with the reason (its torque is 0
    until then, so the plant stepped before it does not refuse first), the master stops with it,
    and the rows recorded so far are kept."""
    from fmpy.util import read_csv

    from ftlm_io.errors import FtlmError

    output = tmp_path / "run.csv"
    with pytest.raises(FtlmError, match="controller: fmi2DoStep returned (discard|error) at t = 0 s: .*barrier violated "
                                        "on joint 1.*torque outputs NaN"):
        simulate(built_products[system], stop_time=1.0, step_size=1e-3, parameter_set="paper-simulation",
                 overrides={**sampling, "controller.k_b_1": 0.05, "plant.theta1_0": 0.1}, output=output,
                 progress=False)
    rows = read_csv(str(partial_path(tmp_path / "run.csv")))
    assert len(rows) == 1 and rows["controller.tau1"][0] == 0.0


@pytest.mark.parametrize("model", ["FixedTimeController", "FixedTimeControllerNative"])
def test_with_the_delay_a_host_that_ignores_the_refused_step_reads_nan_torque(built_products, model):
    from fmu_tools import OpenedFMU
    from fmpy.fmi1 import FMICallException

    fmu = OpenedFMU(str(built_products[model]))
    try:
        fmu.initialize({"k_b_1": 0.05})                       # the defaults: implicit, delay
        fmu.set("theta1", 0.1)                                 # |f1_1| = 0.1 rad > k_b_1
        assert fmu.get("tau1", "tau2") == [0.0, 0.0]           # before the first step
        with pytest.raises(FMICallException):
            fmu.slave.doStep(0.0, 1e-3)
        tau = fmu.get("tau1", "tau2")
        assert np.isnan(tau).all() and fmu.slave.getInteger([fmu.vr["barrier_status"]]) == [1]
        errors = [text for level, text in fmu.messages if level >= 3]
        assert any("barrier violated on joint 1" in text and "NaN" in text for text in errors), errors
    finally:
        fmu.close()
