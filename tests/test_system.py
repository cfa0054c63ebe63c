"""The shipped system: built SSPs, the master against the in-process loop, the CLI main paths."""
import json
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm_analysis import closed_loop
from ftlm_controller import FixedTimeController, PSFController
from ftlm_controller.gains import FixedTimeGains, PSFGains
from ftlm_controller.reference import ReferenceGenerator, ReferenceParams
from ftlm_plant import Plant
from ftlm.cli import main
from ftlm_cosim.master import simulate
from ftlm.parameter_sets import PARAMETER_SETS
from ssp.schema import validate_ssd, validate_ssv

SYSTEMS = ["FTLM", "FTLM_PSF"]


@pytest.mark.parametrize("system", SYSTEMS)
def test_every_file_in_the_ssp_validates(built_products, system):
    with zipfile.ZipFile(built_products[system]) as archive:
        names = archive.namelist()
        assert "SystemStructure.ssd" in names
        validate_ssd(archive.read("SystemStructure.ssd"), "SystemStructure.ssd")
        ssvs = [n for n in names if n.endswith(".ssv")]
        assert {"resources/paper-simulation.ssv", "resources/paper-experiment.ssv"} <= set(ssvs)
        for name in ssvs:
            validate_ssv(archive.read(name), name)
        assert {"resources/Reference.fmu", "resources/FTLMPlant.fmu"} <= set(names)


@pytest.mark.parametrize("system, law", [
    ("FTLM", lambda: FixedTimeController(FixedTimeGains())),
    ("FTLM_PSF", lambda: PSFController(PSFGains())),
])
def test_master_reproduces_the_in_process_loop_bit_for_bit(built_products, system, law):
    stop, step = 1.0, 1e-3
    # paper-simulation: the law as written (explicit, no delay) on the plain square reference, which is
    # the in-process law with the paper's gains on ReferenceParams.plain()
    result = simulate(built_products[system], stop_time=stop, step_size=step, progress=False,
                      parameter_set="paper-simulation")
    columns = {name: i for i, name in enumerate(result.columns)}
    expected = closed_loop.simulate(law(), Plant(), ReferenceGenerator(ReferenceParams.plain()), stop, step)
    assert np.array_equal(result.data[:, columns["time"]], expected["time"])
    pairs = {"plant.theta1": "theta1", "plant.theta2": "theta2", "plant.dtheta2": "dtheta2",
             "plant.alpha1": "alpha1", "plant.dalpha2": "dalpha2", "plant.tau1_applied": "tau1_applied",
             "reference.theta2_ref": "theta2_ref", "controller.tau1": "tau1", "controller.tau2": "tau2"}
    for column, signal in pairs.items():
        assert np.array_equal(result.data[:, columns[column]], expected[signal]), column
    assert np.abs(expected["tau1"]).max() > 1.0  # the loop did something


@pytest.mark.parametrize("system, parameter_set, stop, step", [
    ("FTLM", "paper-simulation", 1.0, 1e-3),
    ("FTLM", "tuned-simulation", 0.5, 5e-4),     # variant 1: the controller reads the deflections
    ("FTLM", "tuned-virtual-rig", 0.5, 1e-3),    # sensor models: the controller sees measurements
    ("FTLM_PSF", "paper-simulation", 1.0, 1e-3),
])
def test_master_jacobi_coupling_reproduces_the_in_process_jacobi_loop(built_products, system, parameter_set,
                                                                      stop, step):
    from ftlm.studies.rig_study import make_controllers, make_plant

    values = PARAMETER_SETS[parameter_set]
    result = simulate(built_products[system], stop_time=stop, step_size=step, parameter_set=parameter_set,
                      progress=False, coupling="jacobi")
    columns = {name: i for i, name in enumerate(result.columns)}
    def law():
        ft, psf, _ = make_controllers(values)
        return ft if system == "FTLM" else psf

    expected = closed_loop.simulate(law(), make_plant(values), ReferenceGenerator(ReferenceParams.plain()), stop, step, coupling="jacobi")
    assert np.array_equal(result.data[:, columns["time"]], expected["time"])
    pairs = {"plant.theta1_true": "theta1", "plant.theta2_true": "theta2", "plant.alpha2_true": "alpha2",
             "plant.dtheta2": "dtheta2" if parameter_set != "tuned-virtual-rig" else None,
             "plant.tau2_applied": "tau2_applied", "reference.theta2_ref": "theta2_ref",
             "controller.tau1": "tau1", "controller.tau2": "tau2"}
    for column, signal in pairs.items():
        if signal is not None:
            assert np.array_equal(result.data[:, columns[column]], expected[signal]), column
    # ... and the delay is real: Gauss-Seidel gives other floats
    gauss_seidel = closed_loop.simulate(law(), make_plant(values), ReferenceGenerator(ReferenceParams.plain()), stop, step)
    assert not np.array_equal(gauss_seidel["tau1"], expected["tau1"])


def test_the_in_process_jacobi_loop_fails_at_the_masters_step(built_products):
    from ftlm_controller.fixed_time import BarrierViolation

    plant = Plant()
    with pytest.raises(BarrierViolation, match="joint 2"):
        closed_loop.simulate(FixedTimeController(FixedTimeGains()), plant, ReferenceGenerator(ReferenceParams.plain()), 1.0, 2e-3,
                             coupling="jacobi")
    with pytest.raises(Exception, match=f"fmi2DoStep returned discard at t = {plant.time:.9g} s"):
        simulate(built_products["FTLM"], stop_time=1.0, step_size=2e-3, parameter_set="paper-simulation",
                 progress=False, coupling="jacobi")


def test_ftlm_run_writes_a_csv(built_products, tmp_path, capsys):
    output = tmp_path / "run.csv"
    assert main(["run", str(built_products["FTLM"]), "--stop-time", "0.2", "--output", str(output), "--quiet"]) == 0
    data = read_csv(str(output))
    assert len(data) == 201 and data["time"][-1] == pytest.approx(0.2)
    assert "plant.alpha2" in data.dtype.names and "controller.tau1" in data.dtype.names
    assert not (tmp_path / "run.ftlm-partial.csv").exists()


def test_experiment_parameter_set_is_applied(built_products):
    result = simulate(built_products["FTLM"], stop_time=0.01, parameter_set="paper-experiment", progress=False)
    assert result.parameters["controller.K11_1"] == PARAMETER_SETS["paper-experiment"]["controller.K11_1"] == 20.0
    assert result.parameters["controller.k_b_1"] == 0.5


def test_set_overrides_a_parameter(built_products):
    base = simulate(built_products["FTLM_PSF"], stop_time=0.3, progress=False)
    stiffer = simulate(built_products["FTLM_PSF"], stop_time=0.3, progress=False,
                       overrides={"controller.K1_1": "80"})
    assert stiffer.parameters["controller.K1_1"] == 80.0
    assert not np.array_equal(base.data, stiffer.data)


def test_runs_are_deterministic(built_products):
    first = simulate(built_products["FTLM"], stop_time=0.3, progress=False)
    second = simulate(built_products["FTLM"], stop_time=0.3, progress=False)
    assert np.array_equal(first.data, second.data)


def test_info_lists_components_and_parameter_sets(built_products, capsys):
    assert main(["info", str(built_products["FTLM"])]) == 0
    text = capsys.readouterr().out
    for word in ("reference", "controller", "plant", "paper-simulation", "paper-experiment", "N.m"):
        assert word in text


def test_compare_writes_metrics_and_figures(built_products, tmp_path):
    build_dir = built_products["FTLM"].parent
    out = tmp_path / "compare"
    # 5 s: the shaped reference's first transition ends near 1.5 s, so every steady-state window
    # (up to 4 s before the end) has something to measure
    assert main(["compare", "--build-dir", str(build_dir), "--output-dir", str(out),
                 "--stop-time", "5.0", "--quiet"]) == 0
    document = json.loads((out / "metrics.json").read_text())
    assert document["scenario"] == "default"   # no --scenario: what every importer gets
    required = ["tracking_error_max_deg", "tracking_error_peak_to_peak_deg", "tracking_error_steady_state_deg",
                "vibration_max_deg", "vibration_peak_to_peak_deg", "vibration_steady_state_deg",
                "torque_peak_Nm", "barrier_margin_min_rad"]
    for controller in ("fixed_time_default", "psf"):
        for key in required:
            values = document["controllers"][controller][key]
            assert len(values) == 2 and all(isinstance(v, float) for v in values), (controller, key)
    for name in ("fig3_tracking.png", "fig4_vibration.png", "fig5_tracking_error.png", "fig6_control_input.png",
                 "fixed_time_default.csv", "psf.csv", "metrics.md"):
        assert (out / name).stat().st_size > 0, name
