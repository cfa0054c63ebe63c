"""SI base-unit exponents for the unit strings our FMUs use (for ssc:Units)."""

from __future__ import annotations

__all__ = ["BASE_UNITS", "base_unit"]

# unit name -> {SI base unit: exponent}, plus optional factor/offset
BASE_UNITS: dict[str, dict[str, float]] = {
    "1": {},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "rad/s^2": {"rad": 1, "s": -2},
    "deg": {"rad": 1, "factor": 0.017453292519943295},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m.s": {"kg": 1, "m": 2, "s": -1},
    "N/m": {"kg": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "A": {"A": 1},
}


def base_unit(name: str, model_description=None) -> dict[str, float] | None:
    """Exponents of a unit: from the FMU's UnitDefinitions if given there, else the table."""
    if model_description is not None:
        for u in getattr(model_description, "unitDefinitions", []) or []:
            if u.name == name and u.baseUnit is not None:
                b = u.baseUnit
                d = {k: getattr(b, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad") if getattr(b, k, 0)}
                if getattr(b, "factor", 1.0) not in (None, 1.0):
                    d["factor"] = b.factor
                if getattr(b, "offset", 0.0) not in (None, 0.0):
                    d["offset"] = b.offset
                return d
    return BASE_UNITS.get(name)
