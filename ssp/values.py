"""Values for FMU variables: exactly the value given, or one error line.

Every value that reaches an FMU variable (SSD bindings, ``.ssv`` parameter sets,
``--set``, sweep values) goes through :func:`fit_value`. Nothing is coerced
silently:

* Real: a float, or an integer that a double holds exactly; not a Boolean.
* Integer / Enumeration: an integer in the FMI 2.0 ``fmi2Integer`` range (32 bits),
  or an integral float in it (``2.0``); not ``2.5``, not ``4294967297``.
* Boolean: ``true``/``false``, ``1``/``0`` (also ``1.0``/``0.0``); not ``0.5``.
* String: a string.
* A unit given with a Real value (``unit="g"`` in an ``.ssv``) that differs from the
  variable's is converted when both units have a definition with the same base-unit
  exponents (the file's ``ssc:Units``, the FMU's UnitDefinitions, ssp.units.BASE_UNITS),
  else refused.

Text (``--set name=value``) is parsed for the variable's type by :func:`parse_value`.
"""
from __future__ import annotations

import math

from ftlm_io.errors import FtlmError
from .fmi_types import ssp_type
from .units import UnitError, base_unit, conversion

__all__ = ["fit_value", "parse_value", "variable_unit", "INT32_MIN", "INT32_MAX"]

INT32_MIN, INT32_MAX = -2 ** 31, 2 ** 31 - 1


def variable_unit(var) -> str | None:
    """The unit of an fmpy ScalarVariable (its own, else its declared type's)."""
    unit = getattr(var, "unit", None)
    if unit:
        return unit
    declared = getattr(var, "declaredType", None)
    return getattr(declared, "unit", None) or None


def _type_name(value) -> str:
    return {bool: "Boolean", int: "Integer", float: "Real", str: "String"}.get(type(value), type(value).__name__)


def fit_value(var, value, where: str, unit: str | None = None, units: dict | None = None, model_description=None):
    """``value`` as the Python value for variable ``var`` (fmpy ScalarVariable), or FtlmError.

    ``where`` names the file/option and the variable; ``unit`` is the value's unit (None:
    the variable's), ``units`` extra unit definitions (the file's ssc:Units). An FMI 3.0
    variable is checked as its SSP type (Float64 as Real, Int32 as Integer)."""
    vtype = ssp_type(var) or var.type
    shown = repr(value)
    if len(shown) > 40:   # e.g. a 400-digit integer: enough to recognise it
        shown = f"{shown[:20]}...({len(shown)} characters)"

    def refuse(why):
        return FtlmError(f"{where}: {_type_name(value)} value {shown} does not fit {vtype} variable "
                         f"{var.name}: {why}")

    if vtype == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise refuse("a Real needs a number")
        if isinstance(value, int):
            # beyond 2**1024 float() overflows; below it, a large integer may round
            if abs(value) >= 2 ** 1024 or float(value) != value:
                raise refuse("a double cannot hold this integer exactly")
            value = float(value)
        return _convert_unit(var, value, unit, units, model_description, where)
    if unit is not None and unit != variable_unit(var):
        raise FtlmError(f"{where}: unit {unit!r} given for {vtype} variable {var.name} (units apply to Reals only)")
    if vtype in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise refuse("an Integer needs a whole number")
        if isinstance(value, float):
            if not math.isfinite(value) or value != math.floor(value):
                raise refuse("not a whole number")
            value = int(value)
        if not INT32_MIN <= value <= INT32_MAX:
            raise refuse(f"outside the fmi2Integer range {INT32_MIN}..{INT32_MAX}")
        return value
    if vtype == "Boolean":
        if isinstance(value, bool):
            return value
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        raise refuse("a Boolean is true/false (or 1/0)")
    if vtype == "String":
        if not isinstance(value, str):
            raise refuse("a String needs text")
        return value
    raise FtlmError(f"{where}: variables of type {vtype} cannot be set")


def _convert_unit(var, value: float, unit, units, model_description, where) -> float:
    target = variable_unit(var)
    if unit is None or target is None or unit == target:
        return value

    def definition(name):
        if units and name in units:
            return units[name]
        return base_unit(name, model_description)

    try:
        factor, offset = conversion(unit, definition(unit), target, definition(target))
    except UnitError as e:
        raise FtlmError(f"{where}: value {value!r} {unit} for {var.name} (unit {target}): {e}") from None
    return factor * value + offset


def parse_value(var, text: str, where: str):
    """``--set`` text -> a Python value of ``var``'s type (then checked by fit_value)."""
    text = text.strip()
    vtype = ssp_type(var) or var.type
    try:
        if vtype == "Real":
            return float(text)
        if vtype in ("Integer", "Enumeration"):
            try:
                return int(text)
            except ValueError:
                return float(text)   # '2.0' is an integer, '2.5' is refused by fit_value
        if vtype == "Boolean":
            low = text.lower()
            if low in ("true", "1"):
                return True
            if low in ("false", "0"):
                return False
            raise ValueError(text)
        return text
    except ValueError:
        raise FtlmError(f"{where}: {text!r} is not a valid {vtype} value") from None
