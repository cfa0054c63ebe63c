"""FMI 3.0 array outputs read with the wrong number of values, as Ecos does (it reads the
array outputs tau / tau_applied with nValues = 1).

FMI 3.0 ("Getting and Setting Variable Values"): nValues is the number of serialized values,
every element of an array counted; it "is added to enable memory safety and other sanity
checks". The native FMUs answer another count with fmi3Error for that call and a log line
naming both counts, write only the values that fit (a short read gets the first elements,
nothing past the host's nValues is written) and stay usable: later calls, steps and floats
are those of an instance that never saw the bad read. A set with the wrong count sets
nothing. pythonfmu3 0.3.4 does not pass nValues to Python: its twins answer a short read
with the first elements and OK, unlogged (docs/interop.md).
"""
from __future__ import annotations

import ctypes

import pytest

from c_host_tools import controller_inputs
from fmu_tools import OpenedFMU3

DT = 1e-3
ERROR = 3
CASES = [("FixedTimeControllerNative", "tau", ("tau1", "tau2")),
         ("FTLMPlantNative", "tau_applied", ("tau1_applied", "tau2_applied"))]


def _raw_get(opened, vrs, n_values, room):
    """fmi3GetFloat64 called directly (fmpy raises on an error and hides what was written):
    (status, the `room` values of a buffer prefilled with -7)."""
    f = opened.slave.dll.fmi3GetFloat64
    f.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32), ctypes.c_size_t,
                  ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
    f.restype = ctypes.c_int
    refs = (ctypes.c_uint32 * len(vrs))(*vrs)
    out = (ctypes.c_double * room)(*([-7.0] * room))
    return f(opened.slave.component, refs, len(vrs), out, n_values), list(out)


def _drive(opened, model, k):
    if "Controller" in model:
        for name, base, slope in controller_inputs():
            opened.set(name, base + slope * k * DT)
    else:
        opened.set("tau1", 1.5 + 0.1 * k)
        opened.set("tau2", -2.5)


@pytest.fixture(scope="module")
def fmi3(built_products):
    from ftlm_native.build import c_compiler

    if not c_compiler():
        pytest.skip("no C compiler: the native FMUs cannot be built on this machine")
    return lambda model: built_products[f"fmi3:{model}"]


@pytest.mark.parametrize("model, array, elements", CASES)
def test_a_short_or_long_array_read_is_an_error_of_that_call_only(fmi3, model, array, elements):
    bad, good = OpenedFMU3(str(fmi3(model)), "bad"), OpenedFMU3(str(fmi3(model)), "good")
    try:
        rows = {}
        for fmu in (bad, good):
            fmu.initialize()
            rows[fmu] = []
        for k in range(30):
            for fmu in (bad, good):
                _drive(fmu, model, k)
            expected = good.get(*elements)
            if k % 10 == 5:
                assert 0.0 not in expected   # values a wrong copy would show
                vr = bad.vr[array]
                status, values = _raw_get(bad, [vr], 1, 3)   # Ecos: one value for the array
                assert status == ERROR and values == [expected[0], -7.0, -7.0]
                assert bad.messages[-1] == (ERROR, "fmi3GetFloat64: nValues = 1, but the value references have 2 "
                                                   "values (an array counts all its elements): only the first 1 "
                                                   "written")
                status, values = _raw_get(bad, [vr, bad.vr[elements[0]]], 4, 5)   # one too many
                assert status == ERROR and values == [*expected, expected[0], -7.0, -7.0]
                assert "nValues = 4, but the value references have 3 values" in bad.messages[-1][1]
                with pytest.raises(Exception):
                    bad.slave.setFloat64([bad.vr["time"]], [1.0, 2.0])   # a set with the wrong count
                status, values = _raw_get(bad, [vr], 2, 3)               # the right count: fine again
                assert status == 0 and values == [*expected, -7.0]
            for fmu in (bad, good):
                rows[fmu].append(fmu.get(*elements))
                fmu.slave.doStep(k * DT, DT)   # raises unless OK: the instance was not poisoned
        assert rows[bad] == rows[good]
        assert sum(status >= ERROR for status, _ in bad.messages) == 9
        assert not [m for m in good.messages if m[0] >= ERROR]
    finally:
        bad.close()
        good.close()


def test_pythonfmu3_twin_answers_a_short_read_with_the_first_element(fmi3):
    """pythonfmu3's C layer copies nValues values of what Python returns: the first element, OK."""
    fmu = OpenedFMU3(str(fmi3("FixedTimeController")))
    try:
        fmu.initialize()
        _drive(fmu, "FixedTimeController", 3)
        expected = fmu.get("tau1", "tau2")
        status, values = _raw_get(fmu, [fmu.vr["tau"]], 1, 2)
        assert status == 0 and values == [expected[0], -7.0]
        fmu.slave.doStep(0.0, DT)
    finally:
        fmu.close()
