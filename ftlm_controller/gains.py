"""Controller gains: the fixed-time law (paper Section 3) and the PSF baseline (eq. 73).

Field names are a contract: they become FMU parameter names. Every per-joint
gain has the suffix ``_1`` (joint / stage 1) or ``_2`` (joint / stage 2).

Defaults are the paper's simulation set (Section 4.1). The experiment set
(Section 5.2) is available as ``FixedTimeGains.paper_experiment()`` and
``PSFGains.paper_experiment()``; Section 5.2 says "the remaining parameters are
the same as in Section IV", so xi, xi_tau and Gamma's unlisted entries keep the
Section 4.1 values.

Units. The paper writes its law in SI numbers with implicit unit coefficients
(e.g. ``(1/2 + mu) f1`` adds a pure number to mu, ``psi |psi|^2`` mixes powers of
the weight unit). The units below are those each gain carries inside its own
term when theta is in rad, theta' in rad/s and torque in N.m; the implicit unit
coefficients are 1 in those units.

========================  =================  ==========================================
field                     unit               role (equation)
========================  =================  ==========================================
K11_i, K12_i              1/s                virtual control gains (eq. 14)
K21_i                     N.m                sign-like torque term (eq. 22)
K22_i                     N.m.s^3/rad^3      cubic torque term (eq. 22)
vartheta1_i               rad^2              f1^2 smoothing threshold (Remark 2)
vartheta2_i               rad^2/s^2          f2^2 smoothing threshold (Remark 3)
mu_i                      1/s                virtual-control damping, |k_b'/k_b| <= mu
Gamma_i, Gamma_tau_i      1/s (per unit)     adaptation rates, Gamma = Gamma_i I_256 (eqs. 32-33)
sigma_i, sigma_tau_i      1 (per unit)       linear leakage (eqs. 32-33)
xi_i, xi_tau_i            1 (S in SI)        Gaussian widths of Z(S), Z(S_tau) (eq. 10)
k_b_i                     rad                barrier bound on |f1_i| (eq. 15)
barrier_guard             int                0 = stop with BarrierViolation, 1 = saturated barrier
K1_i (PSF)                N.m/rad            position gain (eq. 73)
K2_i (PSF)                N.m.s/rad          velocity gain (eq. 73)
========================  =================  ==========================================
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

__all__ = [
    "GainError",
    "FixedTimeGains",
    "PSFGains",
    "BARRIER_STOP",
    "BARRIER_SATURATE",
    "fixed_time_gains_from_dict",
    "psf_gains_from_dict",
]

BARRIER_STOP = 0
"""barrier_guard = 0: compute() raises BarrierViolation when |f1_i| >= k_b_i."""
BARRIER_SATURATE = 1
"""barrier_guard = 1: continue with f1 saturated inside the barrier terms."""


class GainError(ValueError):
    """A gain is missing, unknown, non-finite or outside its admissible range."""


# (name suffix-less) -> (lower bound, strict?)  All values must also be finite.
_FT_RULES = {
    "K11": (0.0, True),
    "K12": (0.0, True),
    "K21": (0.0, True),
    "K22": (0.0, True),
    "vartheta1": (0.0, True),
    "vartheta2": (0.0, True),
    "mu": (0.0, False),          # paper: mu >= 0 (nonnegative design coefficient)
    "Gamma": (0.0, True),        # symmetric positive definite -> Gamma_i > 0
    "Gamma_tau": (0.0, True),
    "sigma": (0.0, True),        # paper: sigma_i > 0
    "sigma_tau": (0.0, True),
    "xi": (0.0, True),
    "xi_tau": (0.0, True),
    "k_b": (0.0, True),          # k_b > 0 (Section 3.1)
}

_PSF_RULES = {
    "K1": (0.0, True),
    "K2": (0.0, False),
}


def _coerce_and_check(obj: Any, rules: Mapping[str, tuple[float, bool]]) -> None:
    for f in dataclasses.fields(obj):
        name = f.name
        value = getattr(obj, name)
        if name == "barrier_guard":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise GainError(f"barrier_guard = {value!r}: must be the integer 0 or 1")
            if value not in (0, 1):
                raise GainError(f"barrier_guard = {value!r}: must be 0 (stop) or 1 (saturate)")
            object.__setattr__(obj, name, int(value))
            continue
        base = name.rsplit("_", 1)[0]
        lower, strict = rules[base]
        try:
            fv = float(value)
        except (TypeError, ValueError):
            raise GainError(f"{name} = {value!r}: must be a real number") from None
        if isinstance(value, bool):
            raise GainError(f"{name} = {value!r}: must be a real number, not a bool")
        if not math.isfinite(fv):
            raise GainError(f"{name} = {value!r}: must be finite")
        if strict and not fv > lower:
            raise GainError(f"{name} = {value!r}: must be > {lower:g}")
        if not strict and not fv >= lower:
            raise GainError(f"{name} = {value!r}: must be >= {lower:g}")
        object.__setattr__(obj, name, fv)


class _GainsMixin:
    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base=None):
        """Gains from a ``name -> value`` mapping; names not given keep ``base``'s
        values (default: the Section 4.1 defaults). An unknown name raises
        GainError naming it."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = [k for k in values if k not in names]
        if unknown:
            raise GainError(
                f"unknown gain name(s) for {cls.__name__}: {', '.join(map(str, unknown))}"
            )
        start = base if base is not None else cls()
        return dataclasses.replace(start, **dict(values))

    def as_dict(self) -> dict[str, float | int]:
        """``name -> value`` (the FMU parameter view)."""
        return dataclasses.asdict(self)

    def pair(self, base: str) -> tuple[float, float]:
        """``(base_1, base_2)``, e.g. ``gains.pair("K11")``."""
        return (getattr(self, base + "_1"), getattr(self, base + "_2"))


@dataclass(frozen=True)
class FixedTimeGains(_GainsMixin):
    """Gains of the fixed-time law (eqs. 14, 22, 32-33). Defaults: paper Section 4.1."""

    K11_1: float = 40.0
    K11_2: float = 30.0
    K12_1: float = 10.0
    K12_2: float = 15.0
    K21_1: float = 1.0
    K21_2: float = 0.1
    K22_1: float = 0.001
    K22_2: float = 0.01
    vartheta1_1: float = 0.01
    vartheta1_2: float = 0.001
    vartheta2_1: float = 10.0
    vartheta2_2: float = 10.0
    mu_1: float = 0.1
    mu_2: float = 0.1
    Gamma_1: float = 100.0
    Gamma_2: float = 100.0
    Gamma_tau_1: float = 100.0
    Gamma_tau_2: float = 100.0
    sigma_1: float = 0.8
    sigma_2: float = 0.5
    sigma_tau_1: float = 1.0
    sigma_tau_2: float = 0.8
    xi_1: float = 4.0
    xi_2: float = 4.0
    xi_tau_1: float = 2.0
    xi_tau_2: float = 2.0
    k_b_1: float = 0.6
    k_b_2: float = 0.4
    barrier_guard: int = BARRIER_STOP

    def __post_init__(self) -> None:
        _coerce_and_check(self, _FT_RULES)

    @classmethod
    def paper_simulation(cls) -> "FixedTimeGains":
        """Section 4.1 (same as the defaults)."""
        return cls()

    @classmethod
    def paper_experiment(cls) -> "FixedTimeGains":
        """Section 5.2; xi, xi_tau (not restated there) keep the Section 4.1 values."""
        return cls(
            K11_1=20.0, K11_2=60.0,
            K12_1=10.0, K12_2=15.0,
            K21_1=1.0, K21_2=0.1,
            K22_1=0.001, K22_2=0.001,
            vartheta1_1=0.003, vartheta1_2=0.001,
            vartheta2_1=2.0, vartheta2_2=10.0,
            mu_1=1.0, mu_2=1.0,
            Gamma_1=5.0, Gamma_2=10.0,
            Gamma_tau_1=50.0, Gamma_tau_2=50.0,
            sigma_1=0.1, sigma_2=1.0,
            sigma_tau_1=1.0, sigma_tau_2=0.001,
            k_b_1=0.5, k_b_2=0.4,
        )


@dataclass(frozen=True)
class PSFGains(_GainsMixin):
    """Partial state feedback gains (eq. 73). Defaults: paper Section 4.1."""

    K1_1: float = 50.0
    K1_2: float = 100.0
    K2_1: float = 0.8
    K2_2: float = 0.5

    def __post_init__(self) -> None:
        _coerce_and_check(self, _PSF_RULES)

    @classmethod
    def paper_simulation(cls) -> "PSFGains":
        """Section 4.1 (same as the defaults)."""
        return cls()

    @classmethod
    def paper_experiment(cls) -> "PSFGains":
        """Section 5.2: K1 = [80, 160], K2 = [1, 2]."""
        return cls(K1_1=80.0, K1_2=160.0, K2_1=1.0, K2_2=2.0)


def fixed_time_gains_from_dict(values: Mapping[str, Any], base: FixedTimeGains | None = None) -> FixedTimeGains:
    """``FixedTimeGains.from_dict``: unknown names raise GainError naming them."""
    return FixedTimeGains.from_dict(values, base)


def psf_gains_from_dict(values: Mapping[str, Any], base: PSFGains | None = None) -> PSFGains:
    """``PSFGains.from_dict``: unknown names raise GainError naming them."""
    return PSFGains.from_dict(values, base)
