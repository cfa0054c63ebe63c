"""What the master does differently for an FMI 2.0 and an FMI 3.0 component.

The stepping loop (ftlm_cosim/stepping.c) calls three FMI functions per component, by
address: fmi2GetReal, fmi2SetReal, fmi2DoStep, or for FMI 3.0 fmi3GetFloat64,
fmi3SetFloat64 (the number of values = the number of value references: connectors
are scalars) and fmi3DoStep with its four output flags (:func:`raw_calls`).

fmi3DoStep's ``terminateSimulation`` (an FMU asking the importer to stop) ends
the run like an error, with the FMU's last logged error as the reason (the loop
reports it, the master logs "the FMU requested terminateSimulation at t = ...");
our master never allows early return or event mode, so ``earlyReturn`` and
``eventHandlingNeeded`` stay false.
"""
from __future__ import annotations

import ctypes

from ftlm_io.errors import FtlmError

__all__ = ["instantiate", "raw_calls", "raw_fmi_function", "call_name", "setup_and_enter_initialization",
           "set_start_value"]

# FMI 2.0 function names used in the master's messages -> the FMI 3.0 function that does it
_FMI3_NAMES = {
    "fmi2GetReal": "fmi3GetFloat64", "fmi2SetReal": "fmi3SetFloat64", "fmi2DoStep": "fmi3DoStep",
    "fmi2Reset": "fmi3Reset", "fmi2EnterInitializationMode": "fmi3EnterInitializationMode",
    "fmi2ExitInitializationMode": "fmi3ExitInitializationMode", "fmi2Terminate": "fmi3Terminate",
    "fmi2SetupExperiment": "fmi3EnterInitializationMode",
}


_FMU2_SLAVE = []


def _fmu2_slave_class():
    """fmpy's FMU2Slave, with its ctypes prototypes worked out once per process.

    fmpy derives the argtypes of every FMI function from the annotations of its Python
    wrappers (inspect.signature of ~35 methods) each time it loads an FMU: ~6 ms per FMU
    here. They are the same for every FMU 2.0, so the first FMU's are kept and later FMUs
    get the same prototypes (fmpy's own loader runs whenever the table is missing).
    """
    if _FMU2_SLAVE:
        return _FMU2_SLAVE[0]
    from fmpy.fmi2 import FMU2Slave

    class FMU2SlaveCachedPrototypes(FMU2Slave):   # fmpy picks the FMI version by the class name
        prototypes = None   # [(function name, argnames, argtypes, restype)]

        def _loadFunctions(self):
            table = FMU2SlaveCachedPrototypes.prototypes
            if table is None:
                super()._loadFunctions()
                FMU2SlaveCachedPrototypes.prototypes = [
                    (name, getattr(f, "argnames", None), f.argtypes, f.restype) for name, f in self._functions.items()]
                return
            for name, argnames, argtypes, restype in table:
                f = getattr(self.dll, name)   # FMI 2.0 names the C functions as fmpy does
                f.argnames, f.argtypes, f.restype = argnames, argtypes, restype
                self._functions[name] = f

    _FMU2_SLAVE.append(FMU2SlaveCachedPrototypes)
    return FMU2SlaveCachedPrototypes


def raw_fmi_function(dll, name):
    """A fresh ctypes function for ``name`` (no argtypes; returns a C int, the fmi2Status)."""
    function = dll[name]   # item access makes a new object: fmpy's prototype stays as it is
    function.restype = ctypes.c_int
    return function


def fmi_major(model_description) -> int:
    return 3 if model_description.fmiVersion.startswith("3.") else 2


def call_name(version: int, fmi2_name: str) -> str:
    """The name of the FMI function of ``version`` that does what ``fmi2_name`` does."""
    return _FMI3_NAMES.get(fmi2_name, fmi2_name) if version == 3 else fmi2_name


def instantiate(md, unzipdir, name, log):
    """An instantiated fmpy FMU2Slave or FMU3Slave whose log messages go to ``log``."""
    if fmi_major(md) == 2:
        FMU2Slave = _fmu2_slave_class()
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate(callbacks=log.callbacks, loggingOn=True)
        return fmu
    from fmpy.fmi3 import FMU3Slave

    fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=str(unzipdir),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    # FMI 3.0 log messages arrive formatted: a plain Python callback per instance
    # (fmpy keeps the ctypes wrapper alive on the FMU object)
    fmu.instantiate(loggingOn=True, logMessage=log.fmi3_message)
    return fmu


def raw_calls(fmu, version: int):
    """(get_real, set_real, do_step): the FMU's own fmi2GetReal, fmi2SetReal, fmi2DoStep, or
    fmi3GetFloat64, fmi3SetFloat64, fmi3DoStep, as ctypes function pointers with their C
    prototypes (ftlm_cosim.stepping): the compiled loop calls them by address."""
    from .stepping import (FMI2_DO_STEP, FMI2_GET_REAL, FMI2_SET_REAL, FMI3_DO_STEP, FMI3_GET_FLOAT64,
                           FMI3_SET_FLOAT64, address)

    if version == 2:
        names, types = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep"), (FMI2_GET_REAL, FMI2_SET_REAL, FMI2_DO_STEP)
    else:
        names = ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep")
        types = (FMI3_GET_FLOAT64, FMI3_SET_FLOAT64, FMI3_DO_STEP)
    # item access makes a new function object: fmpy's prototypes stay as they are
    return tuple(prototype(address(fmu.dll[name])) for name, prototype in zip(names, types))


def setup_and_enter_initialization(fmu, version: int, t0: float, t_end: float):
    """fmi2SetupExperiment + fmi2EnterInitializationMode, or fmi3EnterInitializationMode
    (which takes the start and stop time). Raises fmpy's exception on a failed call."""
    if version == 2:
        fmu.setupExperiment(startTime=t0, stopTime=t_end)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=t0, stopTime=t_end)


def set_start_value(fmu, version: int, var, value, where: str):
    """Set one parameter (or input) before initialization, with the call of its type."""
    vr = [var.valueReference]
    vtype = var.type
    if version == 2:
        setters = {"Real": (fmu.setReal, float), "Integer": (fmu.setInteger, int),
                   "Enumeration": (fmu.setInteger, int), "Boolean": (fmu.setBoolean, bool),
                   "String": (fmu.setString, lambda v: str(v).encode())}
    else:
        setters = {"Float64": (fmu.setFloat64, float), "Float32": (fmu.setFloat32, float),
                   "Int32": (fmu.setInt32, int), "Int64": (fmu.setInt64, int), "Int16": (fmu.setInt16, int),
                   "Int8": (fmu.setInt8, int), "UInt32": (fmu.setUInt32, int), "UInt64": (fmu.setUInt64, int),
                   "UInt16": (fmu.setUInt16, int), "UInt8": (fmu.setUInt8, int),
                   "Enumeration": (fmu.setInt64, int), "Boolean": (fmu.setBoolean, bool),
                   "String": (fmu.setString, str)}
    if vtype not in setters:
        raise FtlmError(f"{where}: type {vtype} cannot be set")
    setter, convert = setters[vtype]
    setter(vr, [convert(value)])
