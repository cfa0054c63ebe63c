"""The paper's parameter sets as data (names are ``component.variable``).

Values from /work/shared/notes/controller-notes.md, "Parameter sets":

* ``paper-simulation``: paper Section 4.1.
* ``paper-experiment``: paper Section 5.2.  Section 5.2 does not restate the
  RBF widths xi, xi_tau nor the deadzone b_r, b_l; they are taken from
  Section 4.1 (assumption, documented in docs/ssp.md).

Each set holds the gains of BOTH controllers (fixed-time and PSF) plus the
plant deadzone.  The writer keeps, per SSP, only the names that the FMU of the
component declares as parameters, and fails on a name no FMU declares.
Gamma and Gamma_tau are diagonal gains (Gamma_i I): one scalar per joint.
"""

from __future__ import annotations

__all__ = ["PARAMETER_SETS", "PAPER_SIMULATION", "PAPER_EXPERIMENT", "DESCRIPTIONS"]


def _pair(name: str, v1: float, v2: float, component: str = "controller") -> dict[str, float]:
    return {f"{component}.{name}_1": float(v1), f"{component}.{name}_2": float(v2)}


def _set(**pairs) -> dict[str, float]:
    values: dict[str, float] = {}
    for name, (v1, v2) in pairs.items():
        values.update(_pair(name, v1, v2))
    return values


_DEADZONE = {"plant.b_r1": 1.0, "plant.b_r2": 1.0, "plant.b_l1": -1.0, "plant.b_l2": -1.0}

PAPER_SIMULATION: dict[str, float] = {
    **_set(
        K11=(40, 30), K12=(10, 15), K21=(1, 0.1), K22=(0.001, 0.01),
        vartheta1=(0.01, 0.001), vartheta2=(10, 10), mu=(0.1, 0.1),
        Gamma=(100, 100), Gamma_tau=(100, 100), sigma=(0.8, 0.5), sigma_tau=(1, 0.8),
        xi=(4, 4), xi_tau=(2, 2), k_b=(0.6, 0.4),
        # PSF baseline (eq. 73)
        K1=(50, 100), K2=(0.8, 0.5),
    ),
    **_DEADZONE,
}

PAPER_EXPERIMENT: dict[str, float] = {
    **_set(
        K11=(20, 60), K12=(10, 15), K21=(1, 0.1), K22=(0.001, 0.001),
        vartheta1=(0.003, 0.001), vartheta2=(2, 10), mu=(1, 1),
        Gamma=(5, 10), Gamma_tau=(50, 50), sigma=(0.1, 1), sigma_tau=(1, 0.001),
        xi=(4, 4), xi_tau=(2, 2),  # not restated in Section 5.2: Section 4.1 values
        k_b=(0.5, 0.4),
        K1=(80, 160), K2=(1, 2),
    ),
    **_DEADZONE,  # not restated in Section 5.2: Section 4.1 values
}

PARAMETER_SETS: dict[str, dict[str, float]] = {
    "paper-simulation": PAPER_SIMULATION,
    "paper-experiment": PAPER_EXPERIMENT,
}

DESCRIPTIONS = {
    "paper-simulation": "Paper Section 4.1 (simulation study)",
    "paper-experiment": "Paper Section 5.2 (experiment); xi, xi_tau and deadzone from Section 4.1",
}
