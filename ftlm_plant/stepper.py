"""The stateful plant: fixed-step integration of the FTLM equations.

Integrator: classical 4th-order Runge-Kutta with ``substeps`` equal internal
steps per communication step ``dt``.  The commanded torques are mapped
through saturation (optional) and the deadzone (paper eq. 2) once per
communication step and the resulting applied joint torques are held
constant over the step (zero-order hold), so the right-hand side is smooth
inside a step.  See docs/plant.md, "Integrator".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

from .actuator import applied_torque
from .dynamics import (energy, make_fast_accelerations, model_constants,
                       tip_position)
from .parameters import PlantParameters
from .sensors import Sensors

__all__ = ["Plant", "PlantSnapshot", "STATE_NAMES"]

#: Order of the 8 state values returned by :attr:`Plant.state`.
STATE_NAMES = ("theta1", "alpha1", "theta2", "alpha2",
               "dtheta1", "dalpha1", "dtheta2", "dalpha2")


@dataclass(frozen=True)
class PlantSnapshot:
    """Everything that evolves inside a :class:`Plant` (a copy).

    Plain floats/tuples: picklable, so it can back FMI get/set/serialize
    FMU state.  Does not include the parameters.
    """

    state: Tuple[float, ...]              # 8 values, order STATE_NAMES
    time: float                           # s, sum of the dt stepped
    commanded_torques: Tuple[float, float]  # N m, inputs of the last step
    applied_torques: Tuple[float, float]    # N m, N(tau) of the last step
    sensors: object = None                  # Sensors.get_state() (measured outputs)


class Plant:
    """The flexible two-link manipulator as a discrete-time system.

    >>> plant = Plant()                    # default PlantParameters
    >>> plant.step(2.0, 1.5, 1e-3)         # commanded torques [N m], dt [s]
    >>> theta1, alpha1, theta2, alpha2 = plant.state[:4]
    """

    __slots__ = ("_params", "_constants", "_accelerations", "_substeps",
                 "_state", "_time", "_commanded", "_applied", "_actuator",
                 "_sensors", "_friction")

    def __init__(self, params: Optional[PlantParameters] = None) -> None:
        self._state = [0.0] * 8
        self._time = 0.0
        self._commanded = (0.0, 0.0)
        self._applied = (0.0, 0.0)
        self.set_parameters(PlantParameters() if params is None else params)
        self.reset()

    # ---------------------------------------------------------------- setup
    @property
    def parameters(self) -> PlantParameters:
        return self._params

    def set_parameters(self, params: PlantParameters) -> None:
        """Use new (validated) parameters from the next step on.  The state
        is kept; call :meth:`reset` to start from the new initial state."""
        if not isinstance(params, PlantParameters):
            raise TypeError("params must be a PlantParameters")
        self._params = params
        self._constants = model_constants(params)
        self._accelerations = make_fast_accelerations(self._constants)
        self._substeps = params.substeps
        self._actuator = (
            (params.b_r1, params.b_l1, params.dz_slope1,
             params.saturation_enabled, params.tau_max1),
            (params.b_r2, params.b_l2, params.dz_slope2,
             params.saturation_enabled, params.tau_max2))
        # Coulomb friction on the hubs (0 = off): -Fc tanh(theta'/v), evaluated at
        # the start of the step and held with the torque (docs/plant.md).
        self._friction = ((params.coulomb_friction1, params.coulomb_friction2,
                           params.coulomb_smoothing_velocity)
                          if params.coulomb_friction1 > 0.0 or params.coulomb_friction2 > 0.0
                          else None)
        sensors = Sensors(params)
        self._sensors = sensors if sensors.enabled else None
        if sensors.enabled:
            sensors.reset(self._state)

    def reset(self) -> None:
        """Back to the initial state of the parameters, time 0, torques 0."""
        p = self._params
        x = self._state
        x[0], x[1], x[2], x[3] = p.theta1_0, p.alpha1_0, p.theta2_0, \
            p.alpha2_0
        x[4], x[5], x[6], x[7] = p.dtheta1_0, p.dalpha1_0, p.dtheta2_0, \
            p.dalpha2_0
        self._time = 0.0
        self._commanded = (0.0, 0.0)
        self._applied = (0.0, 0.0)
        if self._sensors is not None:
            self._sensors.reset(x)

    # ---------------------------------------------------------------- state
    @property
    def state(self) -> Tuple[float, ...]:
        """(theta1, alpha1, theta2, alpha2, dtheta1, dalpha1, dtheta2,
        dalpha2) [rad, rad/s]; see :data:`STATE_NAMES`."""
        return tuple(self._state)

    @property
    def measured_state(self) -> Tuple[float, ...]:
        """What the rig's sensors report, same order as :attr:`state`
        (ftlm_plant/sensors.py); equal to :attr:`state` when every sensor
        model is off (the default)."""
        if self._sensors is None:
            return tuple(self._state)
        return self._sensors.measured

    @property
    def time(self) -> float:
        """Simulated time [s] (sum of the dt stepped since reset)."""
        return self._time

    @property
    def commanded_torques(self) -> Tuple[float, float]:
        """(tau1, tau2) commanded in the last step [N m]."""
        return self._commanded

    @property
    def applied_torques(self) -> Tuple[float, float]:
        """(N(tau1), N(tau2)) applied at the joints in the last step [N m]
        (after saturation, if enabled, and the deadzone)."""
        return self._applied

    def energy(self) -> Tuple[float, float]:
        """(T, V) [J] of the current state."""
        x = self._state
        return energy(x[:4], x[4:], self._constants)

    def tip_position(self) -> Tuple[float, float]:
        """(x, y) [m] of the tip of link 2 in the base frame."""
        return tip_position(self._state[:4], self._constants)

    def get_state(self) -> PlantSnapshot:
        """A copy of all evolving internal state (bit-exact)."""
        return PlantSnapshot(tuple(self._state), self._time,
                             self._commanded, self._applied,
                             None if self._sensors is None
                             else self._sensors.get_state())

    def set_state(self, snapshot: PlantSnapshot) -> None:
        """Restore a snapshot from :meth:`get_state` (bit-exact)."""
        if len(snapshot.state) != 8:
            raise ValueError("snapshot.state must have 8 values")
        self._state[:] = [float(v) for v in snapshot.state]
        self._time = float(snapshot.time)
        self._commanded = (float(snapshot.commanded_torques[0]),
                           float(snapshot.commanded_torques[1]))
        self._applied = (float(snapshot.applied_torques[0]),
                         float(snapshot.applied_torques[1]))
        if self._sensors is not None and snapshot.sensors is not None:
            self._sensors.set_state(snapshot.sensors)

    # ----------------------------------------------------------------- step
    def step(self, tau1_commanded: float, tau2_commanded: float,
             dt: float) -> None:
        """Advance one communication step of length ``dt`` [s].

        The applied torques N(tau_i) are computed once from the commanded
        torques (saturation if enabled, then deadzone) and held over the
        step; ``substeps`` classical RK4 steps of ``dt/substeps`` follow.
        Raises ValueError for a non-finite torque or a dt that is not
        finite and > 0.
        """
        if not (dt > 0.0 and dt < math.inf):
            raise ValueError(f"dt = {dt!r}: must be finite and > 0")
        if not (math.isfinite(tau1_commanded)
                and math.isfinite(tau2_commanded)):
            raise ValueError(f"commanded torques ({tau1_commanded!r}, "
                             f"{tau2_commanded!r}): must be finite")
        act1, act2 = self._actuator
        u1 = applied_torque(tau1_commanded, *act1)
        u2 = applied_torque(tau2_commanded, *act2)
        applied = (u1, u2)
        if self._friction is not None:
            fc1, fc2, v_s = self._friction
            u1 -= fc1 * math.tanh(self._state[4] / v_s)
            u2 -= fc2 * math.tanh(self._state[6] / v_s)
        f = self._accelerations
        n = self._substeps
        h = dt / n
        half = 0.5 * h
        sixth = h / 6.0
        x = self._state
        th1, al1, th2, al2, w1, v1, w2, v2 = x
        for _ in range(n):
            # k1
            a1, b1, c1, d1 = f(al1, th2, al2, w1, v1, w2, v2, u1, u2)
            # k2 (positions advanced with velocities, velocities with acc.)
            p1w, p1v, p2w, p2v = (w1 + half * a1, v1 + half * b1,
                                  w2 + half * c1, v2 + half * d1)
            a2, b2, c2, d2 = f(al1 + half * v1, th2 + half * w2,
                               al2 + half * v2, p1w, p1v, p2w, p2v, u1, u2)
            # k3
            q1w, q1v, q2w, q2v = (w1 + half * a2, v1 + half * b2,
                                  w2 + half * c2, v2 + half * d2)
            a3, b3, c3, d3 = f(al1 + half * p1v, th2 + half * p2w,
                               al2 + half * p2v, q1w, q1v, q2w, q2v, u1, u2)
            # k4
            r1w, r1v, r2w, r2v = (w1 + h * a3, v1 + h * b3,
                                  w2 + h * c3, v2 + h * d3)
            a4, b4, c4, d4 = f(al1 + h * q1v, th2 + h * q2w,
                               al2 + h * q2v, r1w, r1v, r2w, r2v, u1, u2)
            # combine: position slopes are the stage velocities
            th1 += sixth * (w1 + 2.0 * (p1w + q1w) + r1w)
            al1 += sixth * (v1 + 2.0 * (p1v + q1v) + r1v)
            th2 += sixth * (w2 + 2.0 * (p2w + q2w) + r2w)
            al2 += sixth * (v2 + 2.0 * (p2v + q2v) + r2v)
            w1 += sixth * (a1 + 2.0 * (a2 + a3) + a4)
            v1 += sixth * (b1 + 2.0 * (b2 + b3) + b4)
            w2 += sixth * (c1 + 2.0 * (c2 + c3) + c4)
            v2 += sixth * (d1 + 2.0 * (d2 + d3) + d4)
        x[0] = th1
        x[1] = al1
        x[2] = th2
        x[3] = al2
        x[4] = w1
        x[5] = v1
        x[6] = w2
        x[7] = v2
        self._time += dt
        self._commanded = (tau1_commanded, tau2_commanded)
        self._applied = applied
        if self._sensors is not None:
            self._sensors.update(x, dt)
