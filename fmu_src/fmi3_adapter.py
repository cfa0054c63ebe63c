"""The FMI 3.0 binding of our slaves (pythonfmu3): :class:`Fmi3Adapter`.

The logic is :class:`adapter_core.AdapterSlave`, the same as in the FMI 2.0
FMUs, guards included; this mixin maps pythonfmu3's calls onto it:

* fmi3GetFloat64/SetFloat64 -> the core's Real get/set, fmi3GetInt32/SetInt32
  -> Integer, fmi3GetBoolean/SetBoolean and the String calls -> the same; the
  value references are the FMI 2.0 ones. The FMI 3.0 extras of
  ``fmi3_description`` are served here: ``time`` and the array outputs
  (``tau`` = [tau1, tau2]), read-only;
* a refused step returns fmi3Error (``Fmi3StepResult(status=error)``, which
  pythonfmu3 passes through), with the same Error log line as in FMI 2.0:
  unlike pythonfmu, pythonfmu3 has a path from Python to an error status;
* the other pythonfmu3 entry points that would raise (Int64 and UInt64 access;
  pythonfmu3's defaults raise TypeError) log an Error and return zeros: an
  exception would be fmi3Fatal, and pythonfmu3 0.3.4 then releases the
  instance's Python objects twice, as pythonfmu 0.7.0 does;
* the core's messages name FMI 2.0's functions; here they are logged with
  FMI 3.0's names (:func:`fmi3_names`);
* the modelDescription.xml is ``fmi3_description``'s, the writer of the
  native FMI 3.0 FMUs too.

pythonfmu3 0.3.4 does not pass fmi3EnterInitializationMode's startTime to
Python (it calls neither ``setup_experiment`` nor anything else with it), so
the slave's time starts at 0 until its first doStep gives the communication
point (the core then checks that later steps continue it). Only the Reference
depends on time: it logs a warning when its first step is not at t = 0 (its
outputs before that step were those of t = 0).

Shipped in the FMI 3.0 FMUs next to ``adapter_core.py``; the entry script of
each FMU (fmu_src/build.py) derives the exported class from the slave class,
:class:`Fmi3Adapter` and ``Fmi3Slave`` (named, for pythonfmu3's loader).
"""
from __future__ import annotations

import ctypes
import math
import re

from adapter_core import UNIT_DEFINITIONS, AdapterSlave, _fmi_call
from fmi3_description import fmi3_variables, model_description
from pythonfmu3 import Fmi3Slave
from pythonfmu3._version import __version__ as PYTHONFMU3_VERSION
from pythonfmu3.enums import Fmi3Status
from pythonfmu3.fmi3slave import Fmi3StepResult

__all__ = ["Fmi3Adapter", "Fmi3Slave", "fmi3_names"]

# FMI 2.0 names in the core's messages -> FMI 3.0's
_FMI3_NAMES = {
    "fmi2GetReal": "fmi3GetFloat64", "fmi2SetReal": "fmi3SetFloat64", "getReal": "fmi3GetFloat64",
    "setReal": "fmi3SetFloat64", "fmi2GetInteger": "fmi3GetInt32", "fmi2SetInteger": "fmi3SetInt32",
    "getInteger": "fmi3GetInt32", "setInteger": "fmi3SetInt32", "fmi2GetBoolean": "fmi3GetBoolean",
    "fmi2SetBoolean": "fmi3SetBoolean", "getBoolean": "fmi3GetBoolean", "setBoolean": "fmi3SetBoolean",
    "fmi2GetString": "fmi3GetString", "fmi2SetString": "fmi3SetString", "getString": "fmi3GetString",
    "setString": "fmi3SetString", "fmi2DoStep": "fmi3DoStep", "doStep": "fmi3DoStep",
    "fmi2Terminate": "fmi3Terminate", "fmi2Reset": "fmi3Reset", "fmi2FreeInstance": "fmi3FreeInstance",
    "fmi2SetupExperiment": "fmi3EnterInitializationMode",
    "fmi2EnterInitializationMode": "fmi3EnterInitializationMode",
    "fmi2ExitInitializationMode": "fmi3ExitInitializationMode", "exitInitializationMode": "fmi3ExitInitializationMode",
    "fmi2GetFMUstate": "fmi3GetFMUState", "fmi2SetFMUstate": "fmi3SetFMUState", "setFMUstate": "fmi3SetFMUState",
    "fmi2DeSerializeFMUstate": "fmi3DeserializeFMUState", "fmi2SerializedFMUstateSize": "fmi3SerializedFMUStateSize",
    "fmi2SerializeFMUstate": "fmi3SerializeFMUState", "canSerializeFMUstate": "canSerializeFMUState",
    "fmi2Fatal": "fmi3Fatal", "fmi2Error": "fmi3Error", "fmi2Discard": "fmi3Discard",
}
_FMI2_WORD = re.compile(r"\b(" + "|".join(sorted(map(re.escape, _FMI3_NAMES), key=len, reverse=True)) + r")\b")


# "x (value reference 3) is Integer, not Real": the FMI 2.0 type names in the core's messages
_FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
_FMI2_TYPES = re.compile(r"\bis (Real|Integer|Boolean), not (Real|Integer|Boolean)\b")


def fmi3_names(message: str) -> str:
    """``message`` with the FMI 2.0 function and type names replaced by FMI 3.0's."""
    message = _FMI2_TYPES.sub(lambda m: f"is {_FMI3_TYPES[m.group(1)]}, not {_FMI3_TYPES[m.group(2)]}", message)
    return _FMI2_WORD.sub(lambda m: _FMI3_NAMES[m.group(1)], message)


_STEP_REFUSED = Fmi3StepResult(status=Fmi3Status.error)
# a result object, not True: pythonfmu3 looks up .status and .terminateSimulation on it, and
# two failed attribute look-ups on True cost more than the rest of the call
_STEP_DONE = Fmi3StepResult()


class Fmi3Adapter(AdapterSlave, Fmi3Slave):
    """The FMI 3.0 side of a slave (see adapter_core.AdapterSlave for the hooks)."""

    STEP_REFUSED = _STEP_REFUSED

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fmi3 = fmi3_variables(self.rows())
        self.time_reference = next(v.value_reference for v in self.fmi3 if v.causality == "independent")
        self.arrays = {v.value_reference: v.elements for v in self.fmi3 if v.elements}
        self.extra_names = {v.value_reference: v.name for v in self.fmi3 if v.value_reference >= len(self.names)}
        self.extra_references = frozenset(self.extra_names)

    # ----------------------------------------------------------------- logging
    def log_error(self, message: str) -> None:
        self.log(fmi3_names(message), Fmi3Status.error)

    def log_warning(self, message: str) -> None:
        self.log(fmi3_names(message), Fmi3Status.warning)

    def log_fatal(self, message: str) -> None:
        self.log(fmi3_names(message), Fmi3Status.fatal)

    # ------------------------------------------------------- FMI 3.0 entry points
    def get_float64(self, vrs):
        if self.extra_references.isdisjoint(vrs):
            return self.get_real(vrs)   # guarded by the core
        try:   # time and arrays: the scalars through the core, then spliced
            scalars = [e for vr in vrs if vr != self.time_reference for e in self.arrays.get(vr, (vr,))]
            values = iter(self.get_real(scalars))
            now = 0.0 if self.communication_point is None else self.communication_point
            out = []
            for vr in vrs:
                if vr == self.time_reference:
                    out.append(now)
                else:
                    out.extend(next(values) for _ in self.arrays.get(vr, (vr,)))
            return out
        except Exception as error:   # pythonfmu3 reads as many values as the host asked for
            self.log_error(f"fmi3GetFloat64: {type(error).__name__}: {error}")
            return [math.nan] * sum(len(self.arrays.get(vr, (vr,))) for vr in vrs)

    @_fmi_call("set_float64")
    def set_float64(self, vrs, values):
        if self.extra_references.isdisjoint(vrs):
            return self.set_real(vrs, values)
        names = ", ".join(f"{self.extra_names[vr]} (value reference {vr})" for vr in vrs
                          if vr in self.extra_references)
        self.log_error(f"fmi3SetFloat64: {names} cannot be set: nothing set")

    def get_int32(self, vrs):
        return self.get_integer(vrs)

    def set_int32(self, vrs, values):
        self.set_integer(vrs, values)

    def do_step(self, current_time, step_size):
        if self.communication_point is None and current_time != 0.0 and _reads_start_time(type(self)):
            self.log_warning(f"first fmi3DoStep at t = {current_time!r}: the outputs before it were those of "
                             "t = 0 (pythonfmu3 0.3.4 does not pass fmi3EnterInitializationMode's startTime)")
        return _STEP_DONE if _core_do_step(self, current_time, step_size) else _STEP_REFUSED

    # Types this FMU has no variables of: pythonfmu3's defaults raise (fmi3Fatal, see above).
    def _no_variables(self, call, kind, vrs):
        if vrs:
            self.log_error(f"{call}: {self._names(vrs)}: this FMU has no {kind} variable; call ignored")

    @_fmi_call("get_int64")
    def get_int64(self, vrs):
        self._no_variables("fmi3GetInt64", "Int64", vrs)
        return [0] * len(vrs)

    @_fmi_call("set_int64")
    def set_int64(self, vrs, values):
        self._no_variables("fmi3SetInt64", "Int64", vrs)

    @_fmi_call("get_uint64")
    def get_uint64(self, vrs):
        self._no_variables("fmi3GetUInt64", "UInt64", vrs)
        return [ctypes.c_uint64(0) for _ in vrs]   # pythonfmu3 reads .value of each

    @_fmi_call("set_uint64")
    def set_uint64(self, vrs, values):
        self._no_variables("fmi3SetUInt64", "UInt64", vrs)

    # ------------------------------------------------------ modelDescription
    def to_xml(self, model_options=dict()):
        cls = type(self)
        return model_description(
            model_name=cls.__name__, instantiation_token="",   # set by fmu_src/build.py
            description=getattr(cls, "description", None), generation_tool=f"ftlm (pythonfmu3 {PYTHONFMU3_VERSION})",
            variables=self.fmi3, feedthrough=self.feedthrough, units=UNIT_DEFINITIONS,
            needs_execution_tool=True, default_experiment=self.DEFAULT_EXPERIMENT)


_core_do_step = AdapterSlave.do_step


def _reads_start_time(cls) -> bool:
    """Whether the slave class defines its own setup_experiment (it takes the start time: the Reference)."""
    for klass in cls.__mro__:
        if klass is Fmi3Adapter or klass is AdapterSlave:
            return False
        if "setup_experiment" in klass.__dict__:
            return True
    return False
