"""Control laws for the flexible two-link manipulator (plain numpy, no FMI).

* FixedTimeController: the paper's NN fixed-time law (Section 3, eqs. 12-22, 32-33).
* SampledData, ComputationDelay: how the fixed-time law is sampled (implicit f2 terms,
  one-sample computation delay compensated by a one-step prediction; sampled.py).
* PSFController: the partial state feedback baseline (eq. 73).
* ReferenceGenerator: smooth square/step/sine references (Assumption 1).
* fixed_time_settling_bound / lemma5_settling_time: T_max (eqs. 8, 54, 63-67).

Both controllers share the adapter API: ``tau = ctrl.compute(theta, dtheta, theta_d,
dtheta_d, ddtheta_d)`` (pure w.r.t. the adaptive state), ``ctrl.advance(dt)`` once
per taken step, ``get_state()/set_state()/reset()``.

The bottom layer: imports numpy and scipy only, nothing of ours (no FMI, no SSP).
"""

from .fixed_time import (BARRIER_SATURATION_FRACTION, BarrierViolation, FixedTimeController,
                         barrier, smooth_sign, virtual_control)
from .gains import (BARRIER_SATURATE, BARRIER_STOP, FixedTimeGains, GainError, PSFGains,
                    fixed_time_gains_from_dict, psf_gains_from_dict)
from .psf import PSFController, psf_torque
from .sampled import EXPLICIT, IMPLICIT, ComputationDelay, SampledData
from .rbf import GaussianRBFBank, cube_centres, gaussian_rbf
from .reference import SINE, SQUARE, STEP, ReferenceError, ReferenceGenerator, ReferenceParams
from .settling import fixed_time_settling_bound, lemma5_settling_time

__all__ = [
    "FixedTimeController", "PSFController", "FixedTimeGains", "PSFGains", "GainError",
    "BarrierViolation", "BARRIER_STOP", "BARRIER_SATURATE", "BARRIER_SATURATION_FRACTION",
    "fixed_time_gains_from_dict", "psf_gains_from_dict",
    "virtual_control", "barrier", "smooth_sign", "psf_torque",
    "SampledData", "ComputationDelay", "EXPLICIT", "IMPLICIT",
    "cube_centres", "gaussian_rbf", "GaussianRBFBank",
    "ReferenceGenerator", "ReferenceParams", "ReferenceError", "SQUARE", "STEP", "SINE",
    "fixed_time_settling_bound", "lemma5_settling_time",
]
