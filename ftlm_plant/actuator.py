"""Actuator nonlinearities of one joint: amplifier saturation and the input
deadzone of paper eq. 2.

Order (see docs/plant.md, "Actuator"): the amplifier limits the *commanded*
torque first (current limit), then the deadzone maps the torque the motor
produces to the torque that reaches the joint::

    applied = deadzone(saturate(commanded, tau_max), b_r, b_l, slope)

(with saturation switched off: ``applied = deadzone(commanded, ...)``).
All functions work on Python floats (scalars).
"""

from __future__ import annotations

__all__ = ["deadzone", "saturate", "applied_torque"]


def deadzone(tau: float, b_r: float, b_l: float, slope: float) -> float:
    """Input deadzone N(tau) of paper eq. 2.

    ``slope*(tau - b_r)`` for ``tau >= b_r``, ``0`` for ``b_l < tau < b_r``,
    ``slope*(tau - b_l)`` for ``tau <= b_l``.  Continuous and exact at the
    breakpoints (``deadzone(b_r, ...) == 0.0``).  Requires b_l <= 0 <= b_r,
    slope > 0 (checked by :class:`~ftlm_plant.parameters.PlantParameters`).
    """
    if tau >= b_r:
        return slope * (tau - b_r)
    if tau <= b_l:
        return slope * (tau - b_l)
    return 0.0


def saturate(tau: float, tau_max: float) -> float:
    """Clip ``tau`` to ``[-tau_max, tau_max]`` (amplifier current limit
    times the joint torque constant Ktg; plant notes, vendor rows)."""
    if tau > tau_max:
        return tau_max
    if tau < -tau_max:
        return -tau_max
    return tau


def applied_torque(commanded: float, b_r: float, b_l: float, slope: float,
                   saturation_enabled: bool, tau_max: float) -> float:
    """Joint torque N(tau) produced by a commanded torque: saturation (if
    enabled) then deadzone."""
    if saturation_enabled:
        commanded = saturate(commanded, tau_max)
    return deadzone(commanded, b_r, b_l, slope)
