"""The compiled stepping loop (ftlm_cosim/stepping.c), loaded with ctypes.

The master (ftlm_cosim.master) builds a :class:`Plan` per run: per component, in evaluation
order, the raw FMI functions, the instance, the value references, where each input comes from
in the state vector X = [time, Y (outputs), U (inputs)] and its factor and offset. Then
``ftlm_step_block`` makes the FMI calls of up to one block of communication steps and records
each row straight into the writer's block; Python flushes the block, shows the progress, and turns
a failed call into the master's error message. Ctrl-C / SIGTERM set ``Plan.stop``, which the loop
reads before each step (the master runs it on a thread of its own, ftlm_cosim.master).

The library is a plain C shared library built by ``pip install`` (setup.py, as the extension
``ftlm_cosim._stepping``; it has no Python module init and is never imported): ctypes releases
the GIL around the call, which a pythonfmu FMU (it runs Python inside its FMI functions) and an
FMU's log callback (a ctypes callback) take back themselves. There is no Python fallback loop.
"""
from __future__ import annotations

import ctypes
import importlib.util

from ftlm_io.errors import FtlmError

__all__ = ["Component", "Plan", "library", "address", "BLOCK_FULL", "FINISHED", "FAILED", "STOPPED", "CALL_NAMES",
           "FMI2_GET_REAL", "FMI2_SET_REAL", "FMI2_DO_STEP", "FMI3_GET_FLOAT64", "FMI3_SET_FLOAT64", "FMI3_DO_STEP"]

LIBRARY_MODULE = "ftlm_cosim._stepping"
BLOCK_FULL, FINISHED, FAILED, STOPPED = 0, 1, 2, 3
CALL_NAMES = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")   # the C file's CALL_*, by FMI 2.0 name

# the FMI functions the loop calls, as ctypes prototypes: a function pointer of one of these types
# is callable from Python too (tests wrap the real function in one to inject a fault)
_dbl_p, _bool_p = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_bool)
FMI2_GET_REAL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, _dbl_p)
FMI2_SET_REAL = FMI2_GET_REAL
FMI2_DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)
FMI3_GET_FLOAT64 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32), ctypes.c_size_t,
                                    _dbl_p, ctypes.c_size_t)
FMI3_SET_FLOAT64 = FMI3_GET_FLOAT64
FMI3_DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                                _bool_p, _bool_p, _bool_p, _dbl_p)


class Component(ctypes.Structure):
    """stepping.c's ftlm_component."""
    _fields_ = [("fmi_version", ctypes.c_int), ("instance", ctypes.c_void_p),
                ("get_real", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("ny", ctypes.c_size_t), ("vr_out", ctypes.c_void_p), ("y_off", ctypes.c_size_t),
                ("n1", ctypes.c_size_t), ("n2", ctypes.c_size_t), ("vr_in", ctypes.c_void_p),
                ("u_off", ctypes.c_size_t), ("src", ctypes.c_void_p), ("factor", ctypes.c_void_p),
                ("offset", ctypes.c_void_p), ("identity", ctypes.c_int),
                ("event", ctypes.c_bool), ("terminate", ctypes.c_bool), ("early", ctypes.c_bool),
                ("last_time", ctypes.c_double)]


class Plan(ctypes.Structure):
    """stepping.c's ftlm_plan."""
    _fields_ = [("ncomp", ctypes.c_size_t), ("comps", ctypes.POINTER(Component)), ("X", ctypes.c_void_p),
                ("nx", ctypes.c_size_t), ("ny", ctypes.c_size_t), ("jacobi", ctypes.c_int),
                ("t0", ctypes.c_double), ("t_end", ctypes.c_double), ("h", ctypes.c_double),
                ("n_steps", ctypes.c_int64), ("nanoseconds", ctypes.c_int),
                ("t0_ns", ctypes.c_int64), ("h_ns", ctypes.c_int64),
                ("k", ctypes.c_int64), ("t", ctypes.c_double), ("step_pending", ctypes.c_int),
                ("started", ctypes.c_int), ("fail_component", ctypes.c_int64), ("fail_call", ctypes.c_int),
                ("fail_status", ctypes.c_int), ("terminated", ctypes.c_int), ("fail_time", ctypes.c_double),
                ("terminate_time", ctypes.c_double), ("stop", ctypes.c_int), ("recorded", ctypes.c_int64)]


def address(function) -> int:
    """The C address of a ctypes function (a library's function or a CFUNCTYPE object)."""
    return ctypes.cast(function, ctypes.c_void_p).value


_LIBRARY = []


def library_path():
    """Where pip put the compiled loop, or None."""
    try:
        spec = importlib.util.find_spec(LIBRARY_MODULE)
    except (ImportError, ValueError):
        spec = None
    return spec.origin if spec is not None and spec.origin else None


def library():
    """The loaded stepping library (ctypes.CDLL), with its prototypes; FtlmError if it is missing."""
    if _LIBRARY:
        return _LIBRARY[0]
    path = library_path()
    if path is None:
        raise FtlmError("the master's compiled stepping loop (ftlm_cosim/_stepping, from ftlm_cosim/stepping.c) "
                        "is not installed: reinstall ftlm with a C compiler present "
                        "(pip install --force-reinstall ., or pip install -e . in a checkout)")
    try:
        lib = ctypes.CDLL(path)
    except OSError as e:
        raise FtlmError(f"the master's compiled stepping loop {path} cannot be loaded ({e}): reinstall ftlm "
                        "with a C compiler present (pip install --force-reinstall ., or pip install -e .)") from None
    lib.ftlm_step_block.restype = ctypes.c_int64
    lib.ftlm_step_block.argtypes = [ctypes.POINTER(Plan), ctypes.c_void_p, ctypes.c_int64, ctypes.c_int64,
                                    ctypes.POINTER(ctypes.c_int)]
    lib.ftlm_replay.restype = ctypes.c_int
    lib.ftlm_replay.argtypes = [ctypes.POINTER(Component), ctypes.c_size_t, ctypes.POINTER(ctypes.c_void_p),
                                ctypes.c_int64, ctypes.c_double, ctypes.c_void_p,
                                ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_int64)]
    _LIBRARY.append(lib)
    return lib
