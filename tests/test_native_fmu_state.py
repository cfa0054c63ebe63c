"""FMU states of the native FMUs are distrusted, and serializable (FMI 2.0 and 3.0).

A C host (tests/c_host/state_probe.c) misuses states and instances the way a buggy importer
does: a second free, a freed, foreign or another model's state, the other FMI version's
state, an instance freed twice, a serialized state that is foreign, truncated or corrupted.
Each must give an error status and a log line and leave the instance usable (the probe steps
it afterwards), never a crash or a silent OK. Through fmpy: serialize, deserialize into a
fresh instance, continue: the same floats as the run that was never interrupted.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from c_host_tools import C_HOST_DIR, compile_native_host, needs_valgrind, unpack
from fmu_tools import OpenedFMU, OpenedFMU3
from ftlm_native.build import NATIVE_MODELS

OK, ERROR = 0, 3
# another model of the same FMI version, for the foreign-state probes
OTHER = {m: NATIVE_MODELS[(i + 1) % len(NATIVE_MODELS)] for i, m in enumerate(NATIVE_MODELS)}


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    """(model, fmi version) -> the unpacked native FMU, built once."""
    from ftlm_native.build import build_native_fmu, c_compiler

    if not c_compiler():
        pytest.skip("no C compiler: the native FMUs cannot be built on this machine")
    root = tmp_path_factory.mktemp("native")
    cache = {}

    def get(model, fmi):
        if (model, fmi) not in cache:
            fmu = build_native_fmu(model, root / f"fmi{fmi}", fmi_version=fmi)
            cache[model, fmi] = (fmu, unpack(fmu, root / f"unpacked{fmi}" / model))
        return cache[model, fmi]

    return get


@pytest.fixture(scope="module")
def probe(native, tmp_path_factory):
    exe = compile_native_host(C_HOST_DIR / "state_probe.c", tmp_path_factory.mktemp("probe") / "state_probe")

    def run(name, model, fmi, valgrind=()):
        u = native(model, fmi)[1]
        o = native(OTHER[model], fmi)[1]
        t = native(model, 5 - fmi)[1]
        proc = subprocess.run([*valgrind, str(exe), name, str(fmi), str(u.library), u.guid, str(o.library), o.guid,
                               str(t.library), t.guid], capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0 and proc.stdout.rstrip().endswith("done"), \
            f"{name} on {model} FMI {fmi}: exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
        calls, logs = {}, []
        for line in proc.stdout.splitlines():
            kind, _, rest = line.partition(" ")
            if kind == "call":
                call, status = rest.rsplit(" ", 1)
                calls[call] = int(status)
            elif kind == "log":
                status, _, text = rest.partition(" ")
                logs.append((int(status), text))
        return calls, logs

    return run


def _errors(logs):
    return [text for status, text in logs if status == ERROR]


# probe -> (the calls that must be refused, a part of the first error line)
REFUSED = {
    "free-state-twice": (("free-again",), "FreeFMU{s}: not a live FMU state of this instance"),
    "set-freed-state": (("set-freed",), "SetFMU{s}: not a live FMU state of {model} (freed"),
    "foreign-pointer": (("set-foreign", "free-foreign"), "SetFMU{s}: not a live FMU state of {model}"),
    # another FMU's states live in its own library's registry: refused without being read
    "other-model-state": (("set-other", "free-other-here"),
                          "SetFMU{s}: not a live FMU state of {model} (freed, made by another FMU"),
    "other-version-state": (("set-twin",), "SetFMU{s}: not a live FMU state of {model} (freed, made by another FMU"),
    "serialized-foreign": (("deserialize-other",), 'the state is one of "fmi{fmi} {other} {{'),
    "serialized-other-version": (("deserialize-twin",), 'the state is one of "fmi{twin} {model} {{'),
    "serialized-truncated": (("deserialize-short", "deserialize-header", "deserialize-empty"),
                             "(truncated or padded): refused"),
    "serialized-corrupted": (("deserialize-corrupted",), "checksum mismatch (corrupted bytes): refused"),
}


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", NATIVE_MODELS)
@pytest.mark.parametrize("name", sorted(REFUSED))
def test_misused_state_is_refused_with_a_log_line_and_the_instance_steps_on(probe, name, model, fmi):
    calls, logs = probe(name, model, fmi)
    refused, message = REFUSED[name]
    for call in refused:
        assert calls[call] == ERROR, (call, calls, logs)
    others = {call: status for call, status in calls.items() if call not in refused}
    assert set(others.values()) == {OK}, (others, logs)   # the step after the refusals included
    expected = message.format(s="state" if fmi == 2 else "State", model=model, other=OTHER[model], fmi=fmi,
                              twin=5 - fmi)
    errors = _errors(logs)
    assert len(errors) == len(refused), logs
    assert expected in errors[0], errors


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_a_state_of_another_instance_of_the_model_is_accepted_and_freed_only_by_its_owner(probe, model, fmi):
    calls, logs = probe("other-instance-state", model, fmi)
    assert calls["set-second"] == OK and calls["free-second"] == OK and calls["step"] == OK, (calls, logs)
    assert calls["free-second-here"] == ERROR
    assert _errors(logs) == [f"fmi{fmi}FreeFMU{'state' if fmi == 2 else 'State'}: not a live FMU state of this "
                             "instance (freed already, or made by another instance or FMU): not freed"]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_an_instance_freed_twice_is_logged_not_freed_again(probe, model, fmi):
    calls, logs = probe("free-instance-twice", model, fmi)
    assert _errors(logs) == [f"fmi{fmi}FreeInstance: the instance was freed already: not freed again"]


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_state_calls_on_a_freed_instance_are_errors_that_read_nothing_of_it(probe, model, fmi):
    # the instance is looked up in the registry, not read: nothing is logged (its logger is gone)
    calls, logs = probe("state-calls-on-a-freed-instance", model, fmi)
    assert calls == {"get": OK, "free-state-of-freed": ERROR, "set-state-of-freed": ERROR}, (calls, logs)
    assert not _errors(logs)


@needs_valgrind
@pytest.mark.parametrize("fmi", [2, 3])
def test_valgrind_no_probe_reads_or_frees_memory_that_is_not_the_fmus(probe, fmi):
    """The refusals touch no freed or foreign memory (the registry is checked before a pointer
    is read) and leak nothing: valgrind's invalid reads, writes, frees and definite leaks."""
    valgrind = ["valgrind", "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite", "-q"]
    for name in [*REFUSED, "other-instance-state", "free-instance-twice", "state-calls-on-a-freed-instance",
                 "serialized-round-trip"]:
        probe(name, "FixedTimeControllerNative", fmi, valgrind)   # asserts exit 0 and "done"


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_serialized_round_trip_in_the_c_host(probe, model, fmi):
    calls, logs = probe("serialized-round-trip", model, fmi)
    assert set(calls.values()) == {OK} and not _errors(logs), (calls, logs)


# ------------------------------------------------- serialize, free, deserialize, continue

LOOP = ("ReferenceNative", "FixedTimeControllerNative", "FTLMPlantNative")
PSF_LOOP = ("ReferenceNative", "PSFControllerNative", "FTLMPlantNative")


class _Loop:
    """Native FMUs through fmpy, stepped at DT: every output of each FMU is read after each
    step; an input named like an output of another FMU of the loop is fed from it (the
    reference and the plant feed the controller, the controller's tau1, tau2 the plant),
    the RigidArm2 alone gets smooth torques."""

    def __init__(self, paths, fmi):
        self.fmi = fmi
        opener = OpenedFMU if fmi == 2 else OpenedFMU3
        self.fmus = [opener(str(p), instance_name=Path(p).stem) for p in paths]
        self.inputs, self.outputs = [], []
        for fmu in self.fmus:
            variables = fmu.description.modelVariables
            self.outputs.append([v.valueReference for v in variables
                                 if v.causality == "output" and v.type in ("Real", "Float64") and not v.dimensions])
            self.inputs.append([v.name for v in variables if v.causality == "input"])
        self.sources = {}
        for i, fmu in enumerate(self.fmus):
            for name in self.inputs[i]:
                src = next((j for j, other in enumerate(self.fmus) if j != i and name in other.vr
                            and other.variables[name].causality == "output"), None)
                self.sources[i, name] = src

    def get(self, fmu, vrs):
        return (fmu.slave.getReal if self.fmi == 2 else fmu.slave.getFloat64)(vrs)

    def set(self, fmu, vrs, values):
        (fmu.slave.setReal if self.fmi == 2 else fmu.slave.setFloat64)(vrs, values)

    def run(self, first, steps, h=1e-3):
        """Steps first .. first + steps - 1 (t = k h, as a master computes it)."""
        rows = []
        for k in range(first, first + steps):
            t = k * h
            for i, fmu in enumerate(self.fmus):
                names = self.inputs[i]
                values = []
                for name in names:
                    src = self.sources[i, name]
                    if src is None:   # a torque input of the arm alone: smooth, across its deadzone
                        values.append(2.0 * np.sin(0.7 * t) + (0.5 if name.endswith("2") else 0.0))
                    else:
                        values.append(self.get(self.fmus[src], [self.fmus[src].vr[name]])[0])
                if names:
                    self.set(fmu, [fmu.vr[n] for n in names], values)
            row = [t]
            for i, fmu in enumerate(self.fmus):
                row += self.get(fmu, self.outputs[i])
            rows.append(row)
            for fmu in self.fmus:
                fmu.slave.doStep(t, h)
        return rows

    def serialize(self):
        blobs = []
        for fmu in self.fmus:
            state = fmu.slave.getFMUState() if self.fmi == 3 else fmu.slave.getFMUstate()
            blobs.append(fmu.slave.serializeFMUState(state) if self.fmi == 3 else fmu.slave.serializeFMUstate(state))
            (fmu.slave.freeFMUState if self.fmi == 3 else fmu.slave.freeFMUstate)(state)
        return blobs

    def restore(self, blobs):
        for fmu, blob in zip(self.fmus, blobs):
            if self.fmi == 3:
                state = fmu.slave.deserializeFMUState(blob)
                fmu.slave.setFMUState(state)
                fmu.slave.freeFMUState(state)
            else:
                state = fmu.slave.deSerializeFMUstate(blob)
                fmu.slave.setFMUstate(state)
                fmu.slave.freeFMUstate(state)

    def initialize(self):
        for fmu in self.fmus:
            fmu.initialize()

    def close(self):
        for fmu in self.fmus:
            fmu.close()


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("loop", [LOOP, PSF_LOOP, ("RigidArm2",)], ids=["fixed-time", "psf", "rigid-arm"])
def test_serialized_state_restored_in_fresh_instances_continues_bit_for_bit_over_20_s(native, loop, fmi):
    """20 s at 1 ms: the run never interrupted, and the run that at 10 s serializes every FMU,
    frees the instances, instantiates new ones, deserializes into them and goes on."""
    paths = [native(m, fmi)[0] for m in loop]
    whole = _Loop(paths, fmi)
    try:
        whole.initialize()
        uninterrupted = whole.run(0, 20000)
    finally:
        whole.close()
    first = _Loop(paths, fmi)
    try:
        first.initialize()
        before = first.run(0, 10000)
        blobs = first.serialize()
        assert all(len(b) > 100 for b in blobs)
    finally:
        first.close()
    second = _Loop(paths, fmi)
    try:
        second.initialize()
        second.restore(blobs)
        after = second.run(10000, 10000)
        assert not any(status >= ERROR for fmu in second.fmus for status, _ in fmu.messages)
    finally:
        second.close()
    a, b = np.array(uninterrupted), np.array(before + after)
    assert np.all(np.isfinite(a)) and np.ptp(a[:, 1:], axis=0).max() > 0.01   # something moved
    assert a.shape == b.shape and np.array_equal(a, b)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_the_native_fmus_declare_serializable_state_and_validate(native, model, fmi):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    fmu = native(model, fmi)[0]
    md = read_model_description(str(fmu))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert validate_fmu(str(fmu)) == []
