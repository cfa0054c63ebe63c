"""The master orders components by the outputs that connections read: an output with direct
feedthrough that nothing reads (the native plant's tau_applied) makes no loop and orders
nothing; one that a connection reads does."""
from __future__ import annotations

import zipfile
from types import SimpleNamespace

import pytest

from ftlm_cosim.master import Simulation
from ftlm_io.errors import FtlmError


def _component(inputs, outputs):
    variables = {n: SimpleNamespace(name=n, causality="input") for n in inputs}
    variables.update({n: SimpleNamespace(name=n, causality="output") for n in outputs})
    return SimpleNamespace(variables=variables, connectors={n: v for n, v in variables.items()})


def _ordered(components, deps, connections):
    """A Simulation whose _evaluation_order ran on a package of stand-in components."""
    sim = Simulation.__new__(Simulation)
    sim.package = SimpleNamespace(
        components=components,
        connections=[SimpleNamespace(start_element=a, start_connector=b, end_element=c, end_connector=d)
                     for a, b, c, d in connections])
    sim._deps = deps
    sim._order = sim._evaluation_order()
    return sim


def _order(components, deps, connections):
    sim = _ordered(components, deps, connections)
    assert sim._order_problem is None
    return sim._order


# SSD order controller first: only the edges decide that the plant comes first
COMPONENTS = {"controller": _component(["theta1"], ["tau1"]),
              "plant": _component(["tau1"], ["theta1", "tau1_applied"]),
              "monitor": _component(["u"], ["y"])}
DEPS = {"controller": {"tau1": ["theta1"]},                       # feedthrough
        "plant": {"theta1": [], "tau1_applied": ["tau1"]},        # tau_applied declared on tau
        "monitor": {"y": ["u"]}}
LOOP = [("plant", "theta1", "controller", "theta1"), ("controller", "tau1", "plant", "tau1")]


def test_an_unread_feedthrough_output_makes_no_loop_and_orders_nothing():
    assert _order(COMPONENTS, DEPS, LOOP) == ["plant", "controller", "monitor"]


def test_the_same_plant_without_the_dependency_gives_the_same_order():
    deps = dict(DEPS, plant={"theta1": [], "tau1_applied": []})
    assert _order(COMPONENTS, deps, LOOP) == _order(COMPONENTS, DEPS, LOOP)


def test_a_read_feedthrough_output_orders_its_component_after_the_source():
    # tau1_applied read by the monitor: the plant must follow the controller, which follows the
    # plant (theta1): no variable-level loop, but no component order either. Jacobi coupling
    # needs none (SSD order); a Gauss-Seidel run is refused in one line saying why.
    sim = _ordered(COMPONENTS, DEPS, LOOP + [("plant", "tau1_applied", "monitor", "u")])
    assert sim._order == ["controller", "plant", "monitor"]
    assert sim._order_problem.startswith("components controller, plant feed each other through direct "
                                         "feedthrough without a variable-level loop")
    with pytest.raises(FtlmError, match="per-output evaluation is not supported by Gauss-Seidel coupling"):
        sim.run(stop_time=1.0)


def test_a_read_feedthrough_output_that_closes_a_cycle_is_an_algebraic_loop():
    controller = _component(["theta1", "applied"], ["tau1"])
    components = dict(COMPONENTS, controller=controller)
    deps = dict(DEPS, controller={"tau1": ["theta1", "applied"]})
    with pytest.raises(FtlmError, match=r"algebraic loop .*plant\.tau1_applied -> controller\.applied"):
        _order(components, deps, LOOP + [("plant", "tau1_applied", "controller", "applied")])


def test_the_native_package_keeps_its_order(built_products):
    from ftlm_native.build import c_compiler

    if not c_compiler():
        pytest.skip("no C compiler: the native FMUs cannot be built on this machine")
    with Simulation(built_products["FTLM_native"]) as native, Simulation(built_products["FTLM"]) as python:
        assert native._deps["plant"]["tau1_applied"] == ["tau1"]
        assert python._deps["plant"]["tau1_applied"] == []
        assert native._order == python._order
        assert native._order.index("plant") < native._order.index("controller")


def test_a_connected_tau_applied_runs_with_jacobi_and_is_refused_by_gauss_seidel(built_products, tmp_path):
    """FTLM_native.ssp with a rigid arm driven by the plant's tau1_applied: Gauss-Seidel cannot
    order it (the plant would have to answer theta before and tau_applied after the controller)
    and says so before any FMI call; Jacobi needs no order, and the original components give
    the same floats as without the arm."""
    from ftlm_cosim.master import simulate
    from ftlm_native.build import c_compiler
    from ssp_fixtures import add_component

    if not c_compiler():
        pytest.skip("no C compiler: the native FMUs cannot be built on this machine")
    arm = add_component(built_products["FTLM_native"], tmp_path / "arm.ssp", "arm",
                        built_products["FTLM_native"].parent / "fmus" / "RigidArm2.fmu",
                        '<ssd:Connector name="torque1" kind="input"><ssc:Real unit="N.m"/></ssd:Connector>'
                        '<ssd:Connector name="q1" kind="output"><ssc:Real unit="rad"/></ssd:Connector>')
    with zipfile.ZipFile(arm) as zf:
        members = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    members["SystemStructure.ssd"] = members["SystemStructure.ssd"].decode().replace(
        "<ssd:Connections>", '<ssd:Connections><ssd:Connection startElement="plant" startConnector="tau1_applied" '
        'endElement="arm" endConnector="torque1"/>', 1).encode()
    with zipfile.ZipFile(arm, "w", zipfile.ZIP_DEFLATED) as zf:
        for member, data in members.items():
            zf.writestr(member, data)
    with pytest.raises(FtlmError, match="components controller, plant feed each other .* Gauss-Seidel"):
        simulate(arm, stop_time=0.5, progress=False)
    with_arm = simulate(arm, stop_time=0.5, progress=False, coupling="jacobi")
    alone = simulate(built_products["FTLM_native"], stop_time=0.5, progress=False, coupling="jacobi")
    for name in alone.columns:
        assert (with_arm.data[:, with_arm.columns.index(name)] == alone.data[:, alone.columns.index(name)]).all(), name
    q1 = with_arm.data[:, with_arm.columns.index("arm.q1")]
    assert abs(q1[-1]) > 0.0   # the arm moved under the plant's applied torque
