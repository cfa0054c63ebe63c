"""Partial state feedback baseline (paper eq. 73, Section 4.1).

    tau_i = -K1_i (theta_i - theta_d_i) - K2_i (theta_i' - theta_d_i'),  i = 1, 2

Same compute/advance/get_state API as FixedTimeController so the adapter treats
both alike; there is no adaptive state, so advance is a no-op and the state is empty.
"""

from __future__ import annotations

import math

import numpy as np

from .gains import PSFGains

__all__ = ["psf_torque", "PSFController"]


def psf_torque(theta, dtheta, theta_d, dtheta_d, gains: PSFGains) -> np.ndarray:
    """Eq. 73 (allocating reference form)."""
    K1 = np.array(gains.pair("K1"))
    K2 = np.array(gains.pair("K2"))
    return -K1 * (np.asarray(theta, float) - np.asarray(theta_d, float)) \
        - K2 * (np.asarray(dtheta, float) - np.asarray(dtheta_d, float))


class PSFController:
    """Eq. 73 as a discrete-time controller (torque held over each step).

    Diagnostics after compute: ``f1`` (theta - theta_d), ``velocity_error``
    (theta' - theta_d'), ``tau``; ``barrier_status`` is always 0 (no barrier).
    """

    def __init__(self, gains: PSFGains | None = None) -> None:
        self.gains = gains if gains is not None else PSFGains()
        self._K1 = self.gains.pair("K1")
        self._K2 = self.gains.pair("K2")
        self.f1 = np.zeros(2)
        self.velocity_error = np.zeros(2)
        self.tau = np.zeros(2)
        self.barrier_status = 0
        self.barrier_message = ""

    def compute(self, theta, dtheta, theta_d, dtheta_d, ddtheta_d=None) -> np.ndarray:
        """Torque [N.m], new array of shape (2,). ddtheta_d is accepted and unused."""
        e1 = float(theta[0]) - float(theta_d[0])
        e2 = float(theta[1]) - float(theta_d[1])
        v1 = float(dtheta[0]) - float(dtheta_d[0])
        v2 = float(dtheta[1]) - float(dtheta_d[1])
        t1 = -self._K1[0] * e1 - self._K2[0] * v1
        t2 = -self._K1[1] * e2 - self._K2[1] * v2
        if not (math.isfinite(t1) and math.isfinite(t2)):
            raise ValueError(f"PSF controller: non-finite torque from theta={list(theta)}, "
                             f"dtheta={list(dtheta)}, theta_d={list(theta_d)}, dtheta_d={list(dtheta_d)}")
        self.f1[0], self.f1[1] = e1, e2
        self.velocity_error[0], self.velocity_error[1] = v1, v2
        self.tau[0], self.tau[1] = t1, t2
        return np.array((t1, t2))

    def advance(self, dt: float) -> None:
        """No adaptive state: nothing to integrate."""
        dt = float(dt)
        if not (dt >= 0.0 and math.isfinite(dt)):
            raise ValueError(f"advance: dt = {dt!r} must be finite and >= 0")

    def get_state(self) -> dict:
        return {}

    def set_state(self, state: dict) -> None:
        if state:
            raise ValueError(f"PSFController has no state, got keys {sorted(state)}")

    def reset(self) -> None:
        for a in (self.f1, self.velocity_error, self.tau):
            a[...] = 0.0

    def diagnostics(self) -> dict:
        return {"f1": self.f1.copy(), "velocity_error": self.velocity_error.copy(),
                "tau": self.tau.copy(), "barrier_status": 0, "barrier_message": ""}
