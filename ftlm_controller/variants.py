"""Variants of the fixed-time law by composition: the law's internals stay as written.

``variant`` 0, :data:`AS_WRITTEN`: :class:`FixedTimeController` itself (paper
Section 3, eqs. 12-22, 32-33) fed the hub angles theta and rates theta'.

``variant`` 1, :data:`COMPOSITE`: the same law fed, per joint i, a composite
output of hub angle and link deflection instead of the hub angle:

    y_i  = theta_i  + beta_i alpha_i                       (fed as "theta_i")
    y_i' = theta_i' + beta_i alpha_i' + gamma_i alpha_i'   (fed as "theta_i'")

Why (docs/reproduction.md, "Why the links ring"): the paper's Q = [theta, l]
lets the tracked coordinates include the flexible ones, with their desired
values zero. With two actuators we cannot track four coordinates, so each
joint tracks one combination: f1_i = y_i - theta_d_i = (theta_i - theta_d_i)
+ beta_i (alpha_i - 0) is eq. 12 on that output, and the extra gamma_i alpha_i'
in the rate makes f2_i = y_i' - lambda1_i (eq. 13) contain the rate error of the
flexible coordinate, alpha_i' - 0. Nothing inside the law changes: gains,
barrier, networks and adaptation act on y exactly as they act on theta in the
as-written law (so the barrier |f1| < k_b is now on the composite error; the
hub error |theta - theta_d| is reported by the metrics separately).
beta_i < 0 makes the hub yield to the deflection (the hub reference becomes
theta_d - beta alpha: a reference shaped by the deflection); gamma_i > 0 is a
deflection-rate term in the torque's velocity error, the classic active
damping of a flexible link by its own hub. Both at 0 give the as-written law
bit for bit (a test checks this).

What the variant is, told straight (docs/reproduction.md): beta < 0 is a
reference shaped by the deflection and gamma a deflection-rate feedback; the
rate fed is not the derivative of the output fed (y' carries (beta + gamma)
alpha', dy/dt carries beta alpha'), so eq. 17 does not hold for it and the
paper's stability argument does not cover it. The same composition applies to
any law with the compute/advance API: :func:`make_psf` feeds the PSF baseline
(eq. 73) the same y, y', so that the deflection feedback can be compared with
and without the fixed-time law around it.
"""
from __future__ import annotations

import numpy as np

from .fixed_time import FixedTimeController
from .gains import FixedTimeGains, PSFGains
from .psf import PSFController
from .sampled import ComputationDelay, SampledData

__all__ = ["AS_WRITTEN", "COMPOSITE", "VARIANTS", "CompositeOutputController", "make_fixed_time", "make_psf"]

AS_WRITTEN = 0
COMPOSITE = 1
VARIANTS = {AS_WRITTEN: "as written (hub angles)", COMPOSITE: "composite output theta + beta alpha"}


class CompositeOutputController:
    """A law (default: the fixed-time law) on y = theta + beta alpha, y' = theta' + (beta + gamma) alpha'.

    Same compute/advance/get_state API as the wrapped law, with the
    deflections as two more arguments (``uses_deflection`` tells the caller
    to pass them). Diagnostics are the wrapped law's (attribute access is
    forwarded), so ``f1`` is the composite error. ``law``: an existing law
    object to wrap instead (for example a PSFController); then ``gains`` is
    not used.
    """

    uses_deflection = True

    def __init__(self, gains: FixedTimeGains | None = None, beta=(0.0, 0.0), gamma=(0.0, 0.0),
                 law=None, sampling: SampledData | None = None) -> None:
        self.law = law if law is not None else FixedTimeController(gains, sampling)
        self.beta = np.array([float(beta[0]), float(beta[1])])
        self.gamma = np.array([float(gamma[0]), float(gamma[1])])
        if not np.all(np.isfinite(self.beta)) or not np.all(np.isfinite(self.gamma)):
            raise ValueError(f"composite output: beta = {beta!r}, gamma = {gamma!r} must be finite")
        self._rate = self.beta + self.gamma

    def fed_output(self, theta, dtheta, alpha, dalpha):
        """(y, y') fed to the law as its (theta, theta'): y = theta + beta alpha, y' = theta' + (beta + gamma) alpha'."""
        alpha = np.asarray(alpha, dtype=float)
        dalpha = np.asarray(dalpha, dtype=float)
        return (np.asarray(theta, dtype=float) + self.beta * alpha,
                np.asarray(dtheta, dtype=float) + self._rate * dalpha)

    def compute(self, theta, dtheta, theta_d, dtheta_d, ddtheta_d, alpha=(0.0, 0.0), dalpha=(0.0, 0.0)):
        """Torque [N.m] of the law at y, y' (see module doc); pure like the law's compute."""
        y, dy = self.fed_output(theta, dtheta, alpha, dalpha)
        return self.law.compute(y, dy, theta_d, dtheta_d, ddtheta_d)

    def advance(self, dt: float) -> None:
        self.law.advance(dt)

    def get_state(self) -> dict:
        return self.law.get_state()

    def set_state(self, state: dict) -> None:
        self.law.set_state(state)

    def reset(self) -> None:
        self.law.reset()

    def diagnostics(self) -> dict:
        return self.law.diagnostics()

    def __getattr__(self, name):
        # diagnostics (f1, f2, lambda1, weight_norm, barrier_status, ...) are the law's
        if name == "law":
            raise AttributeError(name)
        return getattr(self.law, name)


def make_fixed_time(gains: FixedTimeGains | None = None, variant: int = AS_WRITTEN,
                    beta=(0.0, 0.0), gamma=(0.0, 0.0), sampling: SampledData | None = None):
    """The controller object of a ``variant`` (0 as written, 1 composite output), sampled as
    ``sampling`` says (ftlm_controller.sampled; None: explicit, no delay, the law as written at
    the sample); with ``computation_delay`` 1 wrapped in a ComputationDelay."""
    if variant == AS_WRITTEN:
        law = FixedTimeController(gains, sampling)
    elif variant == COMPOSITE:
        law = CompositeOutputController(gains, beta, gamma, sampling=sampling)
    else:
        raise ValueError(f"variant = {variant!r}: must be 0 (as written) or 1 (composite output)")
    if sampling is not None and sampling.computation_delay:
        return ComputationDelay(law, sampling)
    return law


def make_psf(gains: PSFGains | None = None, variant: int = AS_WRITTEN, beta=(0.0, 0.0), gamma=(0.0, 0.0)):
    """PSF (eq. 73) of a ``variant``: 0 as written (the plain PSFController, untouched), 1 the
    same law on the composite output of :class:`CompositeOutputController` (the same code as
    the fixed-time variant's, so both controllers get exactly the same deflection feedback)."""
    if variant == AS_WRITTEN:
        return PSFController(gains)
    if variant == COMPOSITE:
        return CompositeOutputController(beta=beta, gamma=gamma, law=PSFController(gains))
    raise ValueError(f"variant = {variant!r}: must be 0 (as written) or 1 (composite output)")
