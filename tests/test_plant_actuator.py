"""Deadzone (paper eq. 2) and saturation."""

import pytest

from ftlm_plant import PlantParameters, Plant, applied_torque, deadzone, \
    saturate


def test_deadzone_boundaries_are_exact_zero():
    assert deadzone(1.0, 1.0, -1.0, 2.5) == 0.0
    assert deadzone(-1.0, 1.0, -1.0, 2.5) == 0.0
    assert deadzone(0.3, 0.3, -0.7, 1.0) == 0.0


@pytest.mark.parametrize("tau", [0.0, 0.5, -0.5, 0.999999, -0.999999])
def test_deadzone_inside_is_zero(tau):
    assert deadzone(tau, 1.0, -1.0, 3.0) == 0.0


def test_deadzone_slope_and_sides():
    assert deadzone(3.0, 1.0, -1.0, 1.0) == 2.0
    assert deadzone(3.0, 1.0, -0.5, 2.0) == 4.0
    assert deadzone(-3.0, 1.0, -0.5, 2.0) == -5.0       # 2*(-3 + 0.5)
    assert deadzone(-3.0, 1.0, -1.0, 1.0) == -2.0
    # asymmetric and continuous just outside the breakpoints
    assert deadzone(1.0 + 1e-9, 1.0, -2.0, 1.0) == pytest.approx(1e-9)
    assert deadzone(-2.0 - 1e-9, 1.0, -2.0, 1.0) == pytest.approx(-1e-9)


def test_zero_width_deadzone_is_pure_gain():
    for tau in (-2.0, -0.1, 0.0, 0.1, 2.0):
        assert deadzone(tau, 0.0, 0.0, 1.5) == 1.5 * tau


def test_saturate():
    assert saturate(5.0, 2.0) == 2.0
    assert saturate(-5.0, 2.0) == -2.0
    assert saturate(1.5, 2.0) == 1.5
    assert saturate(-2.0, 2.0) == -2.0


def test_order_saturation_then_deadzone():
    # commanded 5 N m, limit 1.044: applied = 1*(1.044 - 1) = 0.044
    assert applied_torque(5.0, 1.0, -1.0, 1.0, True, 1.044) == \
        pytest.approx(0.044)
    assert applied_torque(-5.0, 1.0, -1.0, 1.0, True, 1.044) == \
        pytest.approx(-0.044)
    assert applied_torque(5.0, 1.0, -1.0, 1.0, False, 1.044) == 4.0
    # the other order would give saturate(4, 1.044) = 1.044: not this model


def test_plant_applies_actuator_per_joint():
    p = PlantParameters(b_r1=0.5, b_l1=-0.2, dz_slope1=2.0,
                        b_r2=1.0, b_l2=-1.0, dz_slope2=1.0,
                        saturation_enabled=True, tau_max1=3.0, tau_max2=1.5)
    plant = Plant(p)
    plant.step(10.0, -10.0, 1e-3)
    assert plant.applied_torques == (2.0 * (3.0 - 0.5), -1.5 + 1.0)
    assert plant.commanded_torques == (10.0, -10.0)
    plant.step(0.4, 0.9, 1e-3)
    assert plant.applied_torques == (0.0, 0.0)
