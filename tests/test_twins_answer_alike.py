"""The pythonfmu FMUs and their native twins answer the calls the validators do not cover
alike: the same log line (word for word) and, afterwards, an instance that steps on with the
same floats. FMI 2.0 (pythonfmu vs fmi2 native) and FMI 3.0 (pythonfmu3 vs fmi3 native),
through fmpy's FMU2Slave / FMU3Slave with a logger callback.

The status differs, and only there: the FMI standard says a call with a wrong value
reference must return an error (FMI 3.0, section 2.2.3 "Status Returned by Functions" and
the value reference rule before it; FMI 2.0 section 2.1.7), which the native FMUs do. pythonfmu
0.7.0 and pythonfmu3 0.3.4 have no path from a Python getter or setter to fmi2Error /
fmi3Error (an exception becomes Fatal, see fmu_src/adapter_core.py), so the pythonfmu twins
return OK with the same line logged at status Error. The test asserts exactly that.
"""
from __future__ import annotations

import shutil

import pytest
from fmpy.fmi1 import FMICallException

from fmu_tools import OpenedFMU, OpenedFMU3

TWINS = [("FixedTimeController", "FixedTimeControllerNative"), ("PSFController", "PSFControllerNative"),
         ("Reference", "ReferenceNative"), ("FTLMPlant", "FTLMPlantNative")]
ERROR = 3
DT = 1e-3
# The settings a controller needs to step well inside its barrier (its inputs start at 0 = the target).
START = {}


@pytest.fixture(scope="module")
def twins(built_products):
    from ftlm_native.build import c_compiler

    if not c_compiler():
        pytest.skip("no C compiler: the native FMUs cannot be built on this machine")

    def get(python, native, fmi):
        prefix = "" if fmi == 2 else "fmi3:"
        return built_products[prefix + python], built_products[prefix + native]

    return get


def _calls(fmu, fmi, other_instance_state):
    """(label, call) of the probe list, for the FMU ``fmu`` (opened, initialized)."""
    variables = fmu.description.modelVariables
    real = "Real" if fmi == 2 else "Float64"
    integer = "Integer" if fmi == 2 else "Int32"
    s = fmu.slave
    get_real, set_real = (s.getReal, s.setReal) if fmi == 2 else (s.getFloat64, s.setFloat64)
    get_int, set_int = (s.getInteger, s.setInteger) if fmi == 2 else (s.getInt32, s.setInt32)
    output = next(v.valueReference for v in variables if v.causality == "output" and v.type == real
                  and not v.dimensions)
    parameter = next(v.valueReference for v in variables if v.causality == "parameter" and v.type == real)
    a_real = next(v.valueReference for v in variables if v.type == real and not v.dimensions)
    ints = [v.valueReference for v in variables if v.type == integer]
    calls = [
        ("get a Real as Integer", lambda: get_int([a_real])),
        ("set a Real as Integer", lambda: set_int([a_real], [1])),
        ("set an output", lambda: set_real([output], [1.0])),
        ("set a fixed parameter after initialization", lambda: set_real([parameter], [0.5])),
        ("get an unknown value reference", lambda: get_real([9999])),
        ("set an unknown value reference", lambda: set_real([9999], [0.0])),
        ("get a Boolean of an unknown value reference", lambda: s.getBoolean([9999])),
        ("get a String", lambda: s.getString([a_real])),
        ("set a String", lambda: s.setString([a_real], ["x"])),
        ("set the state of another instance of the model", lambda: s.setFMUstate(other_instance_state)
         if fmi == 2 else s.setFMUState(other_instance_state)),
    ]
    if ints:
        calls.insert(0, ("get an Integer as Real", lambda: get_real([ints[0]])))
    return calls


def _answer(fmu, call):
    """(the call's status, the lines it logged at status Error)."""
    before = len(fmu.messages)
    try:
        call()
        status = 0
    except FMICallException as error:
        status = error.status
    return status, [text for level, text in fmu.messages[before:] if level >= ERROR]


def _answers(path, fmi, steps=20):
    """label -> (status, the lines logged at status Error), then the outputs after `steps` steps."""
    from fmpy import extract

    opener = OpenedFMU if fmi == 2 else OpenedFMU3
    unzipped = extract(str(path))   # one library, two instances: as a host instantiates one FMU twice
    fmu = opener(str(path), instance_name="probe", unzip_dir=unzipped)
    second = opener(str(path), instance_name="second", unzip_dir=unzipped)
    answers = {}
    try:
        fmu.initialize(START)
        second.initialize(START)
        state = second.slave.getFMUstate() if fmi == 2 else second.slave.getFMUState()
        for label, call in _calls(fmu, fmi, state):
            answers[label] = _answer(fmu, call)
        (second.slave.freeFMUstate if fmi == 2 else second.slave.freeFMUState)(state)
        real = "Real" if fmi == 2 else "Float64"
        outputs = [v.name for v in fmu.description.modelVariables
                   if v.causality == "output" and v.type == real and not v.dimensions]
        rows = []
        for k in range(steps):
            fmu.slave.doStep(k * DT, DT)   # raises unless OK: the instance is usable
            rows.append(fmu.get(*outputs))
        logged = sum(len(lines) for _, lines in answers.values())
        assert not [t for level, t in fmu.messages if level >= ERROR][logged:]   # the steps logged no error
        # after fmi*Terminate: the getters answer (the Terminated state allows them), a set is refused
        fmu.slave.terminate()
        settable = next(v for v in fmu.description.modelVariables if v.causality in ("input", "parameter")
                        and v.type == real)
        set_real = fmu.slave.setReal if fmi == 2 else fmu.slave.setFloat64
        for label, call in (("get outputs after terminate", lambda: rows.append(fmu.get(*outputs))),
                            ("set after terminate", lambda: set_real([settable.valueReference], [0.25]))):
            answers[label] = _answer(fmu, call)
    finally:
        fmu.close()
        second.close()
        shutil.rmtree(unzipped, ignore_errors=True)
    return answers, rows


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("python, native", TWINS, ids=[t[1] for t in TWINS])
def test_twins_log_the_same_line_and_step_on_alike(twins, python, native, fmi):
    python_fmu, native_fmu = twins(python, native, fmi)
    python_answers, python_rows = _answers(python_fmu, fmi)
    native_answers, native_rows = _answers(native_fmu, fmi)
    assert list(python_answers) == list(native_answers)
    for label in python_answers:
        p_status, p_lines = python_answers[label]
        n_status, n_lines = native_answers[label]
        if label in ("set the state of another instance of the model", "get outputs after terminate"):
            assert (p_status, p_lines, n_status, n_lines) == (0, [], 0, []), label   # allowed: both answer
            continue
        assert n_status == ERROR, (label, native_answers[label])    # the standard's answer
        assert p_status == 0, (label, python_answers[label])        # pythonfmu's only non-fatal one
        assert len(n_lines) == 1 and n_lines == p_lines, (label, p_lines, n_lines)
    assert python_rows == native_rows   # both instances step on, bit for bit alike, and read alike after


def _exit_out_of_order(path, fmi, before):
    """fmi*ExitInitializationMode after the calls `before` ("none": right after instantiation;
    "initialized": after a whole initialization; "terminated": after fmi*Terminate): the
    answer (status, Error lines) and the answer of the first doStep after it."""
    from fmpy import extract

    opener = OpenedFMU if fmi == 2 else OpenedFMU3
    unzipped = extract(str(path))
    fmu = opener(str(path), instance_name="order", unzip_dir=unzipped)
    try:
        if before in ("initialized", "terminated"):
            fmu.initialize(START)
            fmu.slave.doStep(0.0, DT)
        if before == "terminated":
            fmu.slave.terminate()
        exit_answer = _answer(fmu, fmu.slave.exitInitializationMode)
        t = 0.0 if before == "none" else DT
        step_answer = _answer(fmu, lambda: fmu.slave.doStep(t, DT))
    finally:
        fmu.close()
        shutil.rmtree(unzipped, ignore_errors=True)
    return exit_answer, step_answer


@pytest.mark.parametrize("before, why", [
    ("none", "called before {f}EnterInitializationMode"),
    ("initialized", "called again after initialization"),
    ("terminated", "called after {f}Terminate")], ids=["without-enter", "twice", "after-terminate"])
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("python, native", TWINS, ids=[t[1] for t in TWINS])
def test_exit_initialization_out_of_order_is_refused_alike(twins, python, native, fmi, before, why):
    """Both twins refuse fmi*ExitInitializationMode outside initialization mode with the same
    line naming the call order, and then refuse to step. The native FMUs return fmi*Error;
    pythonfmu can only return OK (an exception is Fatal), with the line at status Error."""
    python_fmu, native_fmu = twins(python, native, fmi)
    f = f"fmi{fmi}"
    line = f"{f}ExitInitializationMode: {why.format(f=f)}: the instance is not in initialization mode"
    (p_status, p_lines), (p_step, p_step_lines) = _exit_out_of_order(python_fmu, fmi, before)
    (n_status, n_lines), (n_step, n_step_lines) = _exit_out_of_order(native_fmu, fmi, before)
    assert (n_status, n_lines) == (ERROR, [line])
    assert (p_status, p_lines) == (0, [line])
    # the instance steps no more: fmi*Error (native, pythonfmu3), fmi2Discard (pythonfmu)
    assert n_step == ERROR and len(n_step_lines) == 1
    assert p_step == (2 if fmi == 2 else ERROR) and len(p_step_lines) == 1


WRONG_GUID = "{00000000-0000-0000-0000-000000000000}"


def _instantiate_with(path, fmi, guid):
    """Instantiate the FMU at ``path`` with ``guid`` (FMI 3.0: instantiationToken) through fmpy:
    (instantiated, the lines logged at status Error, the FMU's own GUID / token)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    from ftlm_cosim import fmu_log

    description = read_model_description(str(path))
    unzipped = extract(str(path))
    lines = []
    slave = (FMU2Slave if fmi == 2 else FMU3Slave)(
        guid=guid, unzipDirectory=unzipped, modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="wrong-guid")
    key = None
    try:
        if fmi == 2:
            callbacks, key = fmu_log.callbacks(lambda status, text: lines.append((status, text)))
            slave.instantiate(callbacks=callbacks, loggingOn=True)
        else:
            slave.instantiate(loggingOn=True, logMessage=lambda env, status, category, message: lines.append(
                (status, message.decode("utf-8", "replace"))))
        slave.freeInstance()
        instantiated = True
    except Exception:
        instantiated = False
    finally:
        if key is not None:
            fmu_log.release(key)
        shutil.rmtree(unzipped, ignore_errors=True)
    return instantiated, [text for status, text in lines if status >= ERROR], description.guid


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("python, native", TWINS, ids=[t[1] for t in TWINS])
def test_a_wrong_guid_is_refused_by_the_native_twin_naming_both_and_cannot_be_checked_by_pythonfmu(
        twins, python, native, fmi):
    """The native FMUs refuse a GUID (FMI 3.0: instantiationToken) that is not theirs, in one
    line naming both. pythonfmu 0.7.0's fmi2Instantiate does not pass the GUID on (the
    Python slave is built from instance_name, resources, logger and visible only), nor does
    pythonfmu3 0.3.4's CppfmuInstantiateSlave (its token parameter is unnamed): the pythonfmu
    twins cannot check it and instantiate (docs/reliability.md, section 7)."""
    python_fmu, native_fmu = twins(python, native, fmi)
    instantiated, lines, own = _instantiate_with(native_fmu, fmi, WRONG_GUID)
    expected = (f"fmi2Instantiate: the host's GUID {WRONG_GUID} does not match this FMU's GUID {own}: "
                "not instantiated" if fmi == 2 else
                f"fmi3InstantiateCoSimulation: the host's instantiationToken {WRONG_GUID} does not match this "
                f"FMU's instantiationToken {own}: not instantiated")
    assert (instantiated, lines) == (False, [expected])
    assert _instantiate_with(native_fmu, fmi, own)[:2] == (True, [])   # its own GUID instantiates
    instantiated, lines, _ = _instantiate_with(python_fmu, fmi, WRONG_GUID)
    assert (instantiated, lines) == (True, [])   # pythonfmu: not checkable, accepted
