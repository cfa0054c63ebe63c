"""The all-native SSPs (every component a C FMU) give the Python SSPs' CSVs byte for byte
(issue 13 item 2): for every shipped parameter set, over the paper's 20 s at 1 ms."""
from __future__ import annotations

import shutil

import pytest

from ftlm import systems
from ftlm_cosim.master import simulate

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="the native FMUs need a C compiler")

CASES = [(system.name, name) for system in systems.SYSTEMS.values() for name in system.parameter_sets]


def test_every_system_has_a_native_twin_with_the_same_sets(built_products):
    for name, system in systems.SYSTEMS.items():
        twin = systems.NATIVE_SYSTEMS[f"{name}_native"]
        assert twin.parameter_sets == system.parameter_sets
        assert twin.connections == system.connections
        assert [c for c, _ in twin.components] == [c for c, _ in system.components]
        assert all(fmu.endswith("Native.fmu") for _, fmu in twin.components)
        assert built_products[twin.name].is_file()


@pytest.mark.parametrize("system, parameter_set", CASES)
def test_native_ssp_gives_the_python_ssps_csv(built_products, tmp_path, system, parameter_set):
    python_csv, native_csv = tmp_path / "python.csv", tmp_path / "native.csv"
    simulate(built_products[system], parameter_set=parameter_set, output=python_csv, progress=False)
    simulate(built_products[f"{system}_native"], parameter_set=parameter_set, output=native_csv,
             progress=False)
    python_text, native_text = python_csv.read_text(), native_csv.read_text()
    assert python_text.count("\n") == 20_002      # header + t = 0 .. 20 s at 1 ms
    assert native_text == python_text


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_fmu_log_message_from_inside_the_compiled_loop_explains_the_failure(built_products, capfd, coupling):
    """A native FMU logs through the log callback (a ctypes callback) while the compiled loop,
    called without the GIL, is inside its fmi2DoStep: the message reaches stderr and the error."""
    import math

    from ftlm_cosim.master import Simulation
    from ftlm_io.errors import FtlmError

    with Simulation(built_products["FTLM_native"]) as sim:
        plant = sim._by_name["plant"]
        plant.fac[plant.u_names.index("tau1")] = math.nan   # the torque tau1 arrives as y * nan
        plant.identity = False
        with pytest.raises(FtlmError) as raised:
            sim.run(stop_time=0.01, coupling=coupling)
    reason = "fmi2DoStep: non-finite input tau1 = nan at t = 0: step refused"
    assert str(raised.value) == f"component plant: fmi2DoStep returned error at t = 0 s: {reason}"
    assert f"ftlm: plant: [error] {reason}" in capfd.readouterr().err
