"""The FMI side of our slaves, for FMI 2.0 and FMI 3.0 alike: one declarative interface
table per FMU and the bookkeeping and guards around it.

Each slave in ``fmu_src`` declares its variables as a tuple of
:class:`Variable` rows and implements three hooks (``configure``,
``compute_outputs``, ``advance``); :class:`AdapterSlave` does the rest:

* keeps every value in one list indexed by value reference, so getReal/setReal
  are list look-ups (the pythonfmu defaults call a lambda per variable);
* refuses bad input without crashing the host: a non-finite input makes
  doStep log an error naming the variable and refuse the step; an invalid
  parameter fails initialization with a message naming it.

The slaves derive from :class:`AdapterSlave` only, so the same slave module
serves both FMI versions (and the FMUs of both versions can share it in one
Python process). The binding to one FMI version is a mixin that also derives
from that version's pythonfmu base class: ``fmi2_adapter.Fmi2Adapter`` (FMI 2.0,
pythonfmu) and ``fmi3_adapter.Fmi3Adapter`` (FMI 3.0, pythonfmu3). It maps the
FMI calls of its version onto the methods here, writes the modelDescription.xml
and implements the logging hooks (:meth:`AdapterSlave.log_error`, ``log_warning``,
``log_fatal``). The messages here name FMI 2.0's functions; the FMI 3.0 binding
renames them. The class an FMU exports combines the two; fmu_src/build.py writes
it into a small entry script per model and version (``FTLMPlant_fmi2.py``:
``class FTLMPlant(plant_slave.FTLMPlant, fmi2_adapter.Fmi2Adapter)``).

pythonfmu's C layer maps a ``False`` from ``do_step`` to ``fmi2Discard`` and a
Python exception to ``fmi2Fatal``; it has no path from Python to
``fmi2Error`` (pythonfmu3 has one: its binding turns a refused step into
``fmi3Error``). Worse, after such an exception both libraries' free functions
release Python objects twice and the host crashes later, in the garbage
collector (seen with pythonfmu 0.7.0; pythonfmu3 0.3.4 has the same code). So
no exception may leave this adapter: every FMI entry point is guarded
(:func:`_fmi_call`; the hot ones inline), every problem is logged at status
Error with the variable's name, and reported to the host through the step
(``do_step`` returns False: ``fmi2Discard`` with pythonfmu; the other calls
return OK with the Error log line and change nothing). An invalid parameter
is logged during exitInitializationMode and the instance then refuses every
step.

What the guards enforce: value references must name a variable of
the call's type; outputs are never set, fixed parameters only before
exitInitializationMode; exitInitializationMode only after enterInitializationMode
(once; the line names the call order, as the native twins'); doStep must continue the instance's time (the
previous step's end, or the start time); fmi2SetFMUstate takes only a state
of this model; serialization (canSerializeFMUstate="false") writes nothing and
logs an Error. Only a BaseException (a second Ctrl-C in the host, SystemExit)
still leaves as fmi2Fatal: the instance keeps pythonfmu's over-released
objects alive (:meth:`AdapterSlave._escaped`), so the host does not crash
later, and refuses every later call with fmi2Fatal (fatal is sticky).
pythonfmu 0.7.0 does not pass the host's GUID to Python, nor pythonfmu3 0.3.4 the instantiationToken:
it cannot be checked here (the native FMUs refuse a wrong one, naming both).

Standard library only: shipped inside each FMU next to the slave script.
"""
from __future__ import annotations

import functools
import math
import weakref
from operator import itemgetter
from typing import NamedTuple, Sequence

try:  # inside an FMU: shipped next to this file in resources/
    from pythonfmu_exit_guard import guard_pythonfmu_exit
except ImportError:  # imported as fmu_src.adapter_core (the unit table, ftlm_native)
    from .pythonfmu_exit_guard import guard_pythonfmu_exit

# pythonfmu 0.7.0 and pythonfmu3 0.3.4 write into freed memory at process exit (see pythonfmu_exit_guard):
# one extra exit handler per loaded FMU library fixes the order. Called at import, so
# that an instantiation failing in a later import is covered, and for every instance,
# for the libraries of FMUs loaded later (this module is imported once per process).
guard_pythonfmu_exit()

# SI base-unit exponents of every unit our FMUs use (FMI 2.0 section 2.2.2).
UNIT_DEFINITIONS = {
    "1": {},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "rad": {"rad": 1},
    "rad2": {"rad": 2},
    "rad/s": {"rad": 1, "s": -1},
    "rad2/s2": {"rad": 2, "s": -2},
    "rad/s2": {"rad": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m.s3/rad3": {"kg": 1, "m": 2, "s": 1, "rad": -3},
}


class Variable(NamedTuple):
    """One row of an FMU's interface table."""

    name: str
    causality: str  # "input", "output" or "parameter"
    unit: str  # key of UNIT_DEFINITIONS; ignored for Integer and Boolean
    description: str
    start: float | int | bool = 0.0
    type: str = "Real"  # "Real", "Integer" or "Boolean"


CAUSALITIES = ("input", "output", "parameter")
TYPES = {"Real": float, "Integer": int, "Boolean": bool}


_isfinite = math.isfinite

# doStep's currentCommunicationPoint must equal the end of the previous step (or the start
# time) up to this relative tolerance (floor 1 s): hosts compute t_k = t0 + k h, which differs
# from t_(k-1) + h by a few ulps; every native FMU uses the same rule
# (ftlm_native/common/slave_common.h)
COMMUNICATION_POINT_TOLERANCE = 1e-12

# Objects pythonfmu releases once too often when an exception leaves an FMI call (see
# AdapterSlave._escaped): one extra reference each, kept for the life of the process.
_KEEP_ALIVE: list = []

_FMI_ENTRY_POINTS = ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "terminate",
                     "do_step", "get_real", "set_real", "get_integer", "set_integer", "get_boolean",
                     "set_boolean", "get_string", "set_string", "_get_fmu_state", "_set_fmu_state")
_CALL_NAMES = {"setup_experiment": "fmi2SetupExperiment", "enter_initialization_mode": "fmi2EnterInitializationMode",
               "exit_initialization_mode": "fmi2ExitInitializationMode", "terminate": "fmi2Terminate",
               "do_step": "fmi2DoStep", "get_real": "fmi2GetReal", "set_real": "fmi2SetReal",
               "get_integer": "fmi2GetInteger", "set_integer": "fmi2SetInteger", "get_boolean": "fmi2GetBoolean",
               "set_boolean": "fmi2SetBoolean", "get_string": "fmi2GetString", "set_string": "fmi2SetString",
               "_get_fmu_state": "fmi2GetFMUstate", "_set_fmu_state": "fmi2SetFMUstate"}


def _nothing(self, *args):
    return None


def _nans(self, vrs, *args):
    return [math.nan] * len(vrs)


def _zeros(self, vrs, *args):
    return [0] * len(vrs)


def _falses(self, vrs, *args):
    return [False] * len(vrs)


def _empties(self, vrs, *args):
    return [""] * len(vrs)


# what a guarded entry point returns after it logged an exception
_ON_ERROR = {"do_step": lambda self, *args: self.STEP_REFUSED, "get_real": _nans, "get_integer": _zeros,
             "get_boolean": _falses, "get_string": _empties}


def _fmi_call(name):
    """Guard FMI entry point ``name``: after a fatal, refuse (sticky); an Exception is logged
    at status Error and the call returns a harmless result (_ON_ERROR); a BaseException
    leaves as fmi2Fatal with the instance kept alive (AdapterSlave._escaped)."""
    call = _CALL_NAMES.get(name, name)
    on_error = _ON_ERROR.get(name, _nothing)

    def decorate(method):
        @functools.wraps(method)
        def guarded(self, *args):
            if self.fatal:
                self._after_fatal(call)
            try:
                return method(self, *args)
            except Exception as error:
                self.log_error(f"{call}: {type(error).__name__}: {error}")
                return on_error(self, *args)
            except BaseException:
                self._escaped(call)
                raise

        guarded.fmi_guarded = True
        return guarded

    return decorate


class _FmuState:
    """An FMU state (fmi2GetFMUstate): this model's variables and package objects."""

    __slots__ = ("model", "size", "owner", "content")

    def __init__(self, model, size, owner, content):
        self.model, self.size, self.owner, self.content = model, size, owner, content


def _value_getter(refs):
    """refs -> function(values) returning the tuple of values[r] for r in refs (C speed)."""
    if not refs:
        return lambda values: ()
    if len(refs) == 1:
        getter = itemgetter(refs[0])
        return lambda values: (getter(values),)
    return itemgetter(*refs)


class AdapterSlave:
    """Base class of our slaves (through a binding): the interface table plus FMI bookkeeping.

    Subclasses set ``interface`` and ``feedthrough`` (whether outputs depend
    directly on inputs at the same instant) and implement:

    * ``configure(parameters: dict)``: build the package objects from the
      parameter values; raise ``ValueError`` naming a bad parameter;
    * ``compute_outputs()``: write outputs from the current inputs and state
      (after initialization and each step; for a feedthrough slave lazily,
      at the first getReal after its inputs changed);
    * ``advance(time, step_size)``: advance the package objects over one
      communication step; return ``None`` or an error message;
    * ``package_state()`` / ``restore_package_state(state)``: copies of the
      package objects' internal state for FMU state get/set.
    """

    interface: Sequence[Variable] = ()
    feedthrough = False
    DEFAULT_EXPERIMENT = (0.0, 20.0, 1e-3)  # start, stop, step size
    STEP_REFUSED = False   # what a refused step returns to the binding's library (FMI 3.0: fmi3Error)

    def __init_subclass__(cls, **kwargs):
        # a slave that overrides an FMI entry point gets the same guard as ours
        super().__init_subclass__(**kwargs)
        for name in _FMI_ENTRY_POINTS:
            method = cls.__dict__.get(name)
            if method is None or getattr(method, "fmi_guarded", False):
                continue
            if name == "setup_experiment":
                method = _also_note_start_time(method)
            setattr(cls, name, _fmi_call(name)(method))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        guard_pythonfmu_exit()
        self.values: list = []
        self.names: list[str] = []   # by value reference
        self.index = {}
        for row in self.interface:
            self._register(row)
        self.input_refs = [self.index[r.name] for r in self.interface if r.causality == "input"]
        self._input_getter = _value_getter(self.input_refs)
        self.output_refs = [self.index[r.name] for r in self.interface if r.causality == "output"]
        self.parameter_refs = [self.index[r.name] for r in self.interface if r.causality == "parameter"]
        self.initialized = False
        self.in_initialization = False    # between fmi2EnterInitializationMode and fmi2ExitInitializationMode
        self.terminated = False
        self.outputs_stale = True
        self.failure = ""
        self.fatal = ""                   # set when an exception left a call as fmi2Fatal: sticky
        self.communication_point = None   # where the next doStep must start (None: not known yet)

        def refs(types, causalities):
            return frozenset(self.index[r.name] for r in self.interface
                             if r.type in types and r.causality in causalities)

        every = ("input", "output", "parameter")
        self._readable = {t: refs((t,), every) for t in ("Real", "Integer", "Boolean")}
        # settable: inputs and parameters before exitInitializationMode, then inputs only
        # (the parameters have variability fixed), nothing after fmi2Terminate
        self._settable_before = {t: refs((t,), ("input", "parameter")) for t in ("Real", "Integer", "Boolean")}
        self._settable_after = {t: refs((t,), ("input",)) for t in ("Real", "Integer", "Boolean")}
        self._writable = self._settable_before
        self._writable_real = self._writable["Real"]
        self._real_refs = self._readable["Real"]

    # ------------------------------------------------------------------ set-up
    def _register(self, row: Variable) -> None:
        if row.causality not in CAUSALITIES:
            raise ValueError(f"{row.name}: unknown causality {row.causality!r}")
        if row.type == "Real" and row.unit not in UNIT_DEFINITIONS:
            raise ValueError(f"{row.name}: unit {row.unit!r} has no definition")
        reference = len(self.values)
        self.index[row.name] = reference
        self.values.append(TYPES[row.type](row.start))
        self.names.append(row.name)
        self.declare_variable(row, reference)

    def declare_variable(self, row: Variable, reference: int) -> None:
        """Binding hook: make the variable known to the FMI library (value reference ``reference``)."""

    def log_error(self, message: str) -> None:  # pragma: no cover - binding
        raise NotImplementedError

    def log_warning(self, message: str) -> None:  # pragma: no cover - binding
        raise NotImplementedError

    def log_fatal(self, message: str) -> None:  # pragma: no cover - binding
        raise NotImplementedError

    def rows(self) -> list[tuple]:
        """The interface as (name, causality, type, unit, description, start) rows in value
        reference order, the layout the modelDescription writers take."""
        return [(r.name, r.causality, r.type, r.unit, r.description, r.start) for r in self.interface]

    def _is_variable(self, vr) -> bool:
        return isinstance(vr, int) and 0 <= vr < len(self.names)

    def parameters(self) -> dict:
        """The current parameter values by name."""
        return {r.name: self.values[self.index[r.name]] for r in self.interface if r.causality == "parameter"}

    def set_output(self, name: str, value) -> None:
        self.values[self.index[name]] = value

    def value(self, name: str):
        return self.values[self.index[name]]

    # ------------------------------------------------------- FMI entry points
    def _escaped(self, call: str) -> None:
        """A BaseException is leaving ``call``: pythonfmu reports fmi2Fatal, and its error path
        releases this instance, its class and its log queue once more than it holds them
        (fmi2FreeInstance releases them again: the host later crashes in the garbage
        collector). Keep one extra reference to each for good, and refuse every later call."""
        _KEEP_ALIVE.append((self, type(self), self.log_queue))
        if not self.fatal:
            self.fatal = f"{call} ended in fmi2Fatal (an exception left the FMU)"

    def _after_fatal(self, call: str) -> None:
        self.log_fatal(f"{call} refused: {self.fatal}; only fmi2FreeInstance is allowed")
        self._escaped(call)
        raise RuntimeError(f"{call} refused after fmi2Fatal")

    @_fmi_call("setup_experiment")
    def setup_experiment(self, start_time, stop_time, tolerance):
        self.communication_point = start_time

    @_fmi_call("enter_initialization_mode")
    def enter_initialization_mode(self):
        if not (self.initialized or self.terminated or self.failure):
            self.in_initialization = True

    def _not_in_initialization(self) -> str:
        """Why fmi2ExitInitializationMode cannot run now (the call order), or '' when it can.
        The native twins say the same (exit_order_problem in ftlm_native/common/slave_common.h)."""
        if self.in_initialization:
            return ""
        if self.terminated:
            why = "called after fmi2Terminate"
        elif self.initialized:
            why = "called again after initialization"
        elif self.failure:
            why = "called after an error"
        else:
            why = "called before fmi2EnterInitializationMode"
        return f"fmi2ExitInitializationMode: {why}: the instance is not in initialization mode"

    @_fmi_call("exit_initialization_mode")
    def exit_initialization_mode(self):
        # pythonfmu's C layer passes the call through in any state; refused here with an Error
        # line (pythonfmu has no path to fmi2Error, see above) and every later step refused
        wrong_order = self._not_in_initialization()
        if wrong_order:
            self.log_error(wrong_order)
            self.initialized = False   # as the native twin, which goes to its error state
            self.failure = self.failure or f"doStep refused: {wrong_order}"
            return
        self.in_initialization = False
        self._writable = self._settable_after   # fixed parameters: no writes from now on
        self._writable_real = self._writable["Real"]
        self.failure = self._configure_checked()
        if self.failure:
            self.log_error(self.failure)
            return
        self.initialized = True
        self.outputs_stale = True
        self._refresh_outputs()

    @_fmi_call("terminate")
    def terminate(self):
        # pythonfmu's C layer passes doStep and the setters through after fmi2Terminate:
        # refuse them here
        self.initialized = False
        self.terminated = True
        self.failure = "doStep called after fmi2Terminate (only fmi2Reset or fmi2FreeInstance are allowed)"
        self._writable = {t: frozenset() for t in self._settable_after}
        self._writable_real = self._writable["Real"]

    def _names(self, vrs) -> str:
        return ", ".join(self.names[vr] if self._is_variable(vr) else f"unknown value reference {vr}" for vr in vrs)

    def _bad_reference(self, call, vrs, vtype="Real"):
        # A host bug, but an IndexError leaving here would be fmi2Fatal (see above).
        wrong = []
        for vr in vrs:
            if not self._is_variable(vr):
                wrong.append(f"unknown value reference {vr}")
            elif vr not in self._readable[vtype]:
                wrong.append(f"{self.names[vr]} (value reference {vr}) is {self._type_of(vr)}, not {vtype}")
        self.log_error(f"{call}: {', '.join(wrong) or self._names(vrs)}: call ignored")

    def _type_of(self, vr) -> str:
        return next((t for t, refs in self._readable.items() if vr in refs), "not a variable of ours")

    def _refuse_set(self, call, vrs, vtype):
        if self.terminated:
            self.log_error(f"{call}: {self._names(vrs)}: called after fmi2Terminate: nothing set")
            return
        why = []
        for vr in vrs:
            if not self._is_variable(vr):
                why.append(f"unknown value reference {vr}")
            elif vr not in self._readable[vtype]:
                why.append(f"{self.names[vr]} (value reference {vr}) is {self._type_of(vr)}, not {vtype}")
            elif vr in self.output_refs:
                why.append(f"{self.names[vr]} is an output (outputs cannot be set)")
            elif vr not in self._writable[vtype]:
                why.append(f"{self.names[vr]} is a parameter with variability fixed: it can only be set "
                           "before fmi2ExitInitializationMode")
        self.log_error(f"{call}: {'; '.join(why)}: nothing set")

    def _configure_checked(self) -> str:
        """Configure from the parameters; the problem as text, or ''."""
        for reference in self.parameter_refs:
            value = self.values[reference]
            if isinstance(value, float) and not math.isfinite(value):
                return f"invalid parameter: {self.names[reference]} = {value!r} is not finite"
        try:
            self.configure(self.parameters())
        except ValueError as error:  # by contract its message names the parameter
            return f"invalid parameter: {error}"
        except Exception as error:  # no exception may reach pythonfmu (see above)
            # e.g. OverflowError from a huge value: name the parameters that were changed
            changed = ", ".join(
                f"{row.name} = {self.values[self.index[row.name]]!r}"
                for row in self.interface
                if row.causality == "parameter" and self.values[self.index[row.name]] != row.start
            )
            return f"invalid parameter: {type(error).__name__}: {error} (parameters set: {changed or 'none'})"
        return ""

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.fatal:
            self._after_fatal("fmi2DoStep")
        try:
            return self._step(current_time, step_size)
        except Exception as error:  # no exception may reach pythonfmu (see above)
            self.log_error(f"doStep at t = {current_time!r}: {type(error).__name__}: {error}")
            return False
        except BaseException:
            self._escaped("fmi2DoStep")
            raise

    def _step(self, current_time: float, step_size: float) -> bool:
        if not self.initialized:
            self.log_error(self.failure or "doStep called before initialization")
            return False
        latched = self.refused_step(current_time)
        if latched:   # a fault the slave latched (a stopped controller) is the reason, whatever t is
            self.log_error(f"t = {current_time!r}: {latched}")
            return False
        if not (math.isfinite(step_size) and step_size > 0.0):
            self.log_error(f"communication step size {step_size!r} must be finite and > 0")
            return False
        expected = self.communication_point
        if current_time != expected and not (
                expected is None and math.isfinite(current_time)
                or expected is not None
                and abs(current_time - expected) <= COMMUNICATION_POINT_TOLERANCE * max(1.0, abs(expected))):
            self.log_error(f"doStep at t = {current_time!r}: the instance is at t = {expected!r} (the end of its last "
                     "step, or the start time): a communication point that does not continue its time is "
                     "refused (fmi2SetFMUstate goes back)")
            return False
        bad = self._non_finite_inputs()
        if bad:
            self.log_error(f"non-finite input {bad} at t = {current_time!r}: step refused")
            return False
        if not self._refresh_outputs():
            return False
        try:
            problem = self.advance(current_time, step_size)
            if not problem and not self.feedthrough:
                self.compute_outputs()
        except Exception as error:  # no exception may reach pythonfmu (see above)
            problem = f"{type(error).__name__}: {error}"
        if problem:
            self.log_error(f"t = {current_time!r}: {problem}")
            return False
        # A feedthrough slave's outputs follow the next inputs: computed
        # lazily, once those are set (or on a getReal without new inputs).
        self.outputs_stale = self.feedthrough
        self.communication_point = current_time + step_size
        return True

    def _refresh_outputs(self) -> bool:
        """Recompute stale outputs from the current inputs; False on failure."""
        if not self.outputs_stale:
            return True
        self.outputs_stale = False
        try:
            self.compute_outputs()
        except Exception as error:  # no exception may reach pythonfmu (see above)
            self.log_error(f"computing outputs failed: {type(error).__name__}: {error}")
            return False
        return True

    def _non_finite_inputs(self) -> str:
        # Fast path (every step): the sum of finite inputs is finite unless it overflows;
        # a NaN or an infinity makes it non-finite. Only then are the inputs named.
        if _isfinite(sum(self._input_getter(self.values))):
            return ""
        names = [
            f"{self.names[r]} = {self.values[r]!r}"
            for r in self.input_refs
            if not math.isfinite(self.values[r])
        ]
        return ", ".join(names)

    def _outputs_for_get(self):
        # Outputs of a direct-feedthrough slave follow the inputs set at this
        # communication point. A non-finite input is refused later, in
        # doStep, and leaves the outputs as they were.
        if self.outputs_stale and self.initialized and not self._non_finite_inputs():
            self._refresh_outputs()

    def get_real(self, vrs):
        if self.fatal:
            self._after_fatal("fmi2GetReal")
        try:  # try costs nothing until it catches (Python >= 3.11)
            self._outputs_for_get()
            if self._real_refs.issuperset(vrs):
                return list(map(self.values.__getitem__, vrs))
            self._bad_reference("fmi2GetReal", vrs, "Real")
            return [math.nan] * len(vrs)
        except Exception as error:
            self.log_error(f"fmi2GetReal: {type(error).__name__}: {error}")
            return [math.nan] * len(vrs)
        except BaseException:
            self._escaped("fmi2GetReal")
            raise

    def set_real(self, vrs, values):
        if self.fatal:
            self._after_fatal("fmi2SetReal")
        try:
            if self._writable_real.issuperset(vrs):
                store = self.values
                for vr, value in zip(vrs, values):
                    store[vr] = value
                if self.feedthrough:
                    self.outputs_stale = True
            else:
                self._refuse_set("fmi2SetReal", vrs, "Real")
        except Exception as error:
            self.log_error(f"fmi2SetReal: {type(error).__name__}: {error}")
        except BaseException:
            self._escaped("fmi2SetReal")
            raise

    @_fmi_call("get_integer")
    def get_integer(self, vrs):
        self._outputs_for_get()
        if not self._readable["Integer"].issuperset(vrs):
            self._bad_reference("fmi2GetInteger", vrs, "Integer")
            return [0] * len(vrs)
        return [int(self.values[vr]) for vr in vrs]

    @_fmi_call("set_integer")
    def set_integer(self, vrs, values):
        self._set_typed("fmi2SetInteger", "Integer", int, vrs, values)

    @_fmi_call("get_boolean")
    def get_boolean(self, vrs):
        self._outputs_for_get()
        if not self._readable["Boolean"].issuperset(vrs):
            self._bad_reference("fmi2GetBoolean", vrs, "Boolean")
            return [False] * len(vrs)
        return [bool(self.values[vr]) for vr in vrs]

    @_fmi_call("set_boolean")
    def set_boolean(self, vrs, values):
        self._set_typed("fmi2SetBoolean", "Boolean", bool, vrs, values)

    def _set_typed(self, call, vtype, convert, vrs, values):
        if not self._writable[vtype].issuperset(vrs):
            self._refuse_set(call, vrs, vtype)
            return
        for vr, value in zip(vrs, values):
            self.values[vr] = convert(value)
        if self.feedthrough:
            self.outputs_stale = True

    @_fmi_call("get_string")
    def get_string(self, vrs):
        if vrs:
            self.log_error(f"fmi2GetString: {self._names(vrs)}: this FMU has no String variable; call ignored")
        return [""] * len(vrs)

    @_fmi_call("set_string")
    def set_string(self, vrs, values):
        if vrs:
            self.log_error(f"fmi2SetString: {self._names(vrs)}: this FMU has no String variable; nothing set")

    # FMU state: a copy of every variable plus the package objects' state. The
    # C layer keeps the returned Python object, so nothing is serialised and
    # the restore is bit-exact.
    @_fmi_call("_get_fmu_state")
    def _get_fmu_state(self):
        return _FmuState(type(self).__name__, len(self.values), weakref.ref(self), {
            "values": list(self.values),
            "initialized": self.initialized,
            "terminated": self.terminated,
            "outputs_stale": self.outputs_stale,
            "communication_point": self.communication_point,
            "package": self.package_state() if self.initialized else None,
        })

    @_fmi_call("_set_fmu_state")
    def _set_fmu_state(self, state):
        model = getattr(state, "model", None)
        content = getattr(state, "content", None)
        if model != type(self).__name__ or getattr(state, "size", None) != len(self.values) \
                or not isinstance(content, dict):
            origin = model or ("fmi2DeSerializeFMUstate (serialization is not supported)"
                               if isinstance(state, _FmuState) or type(state).__name__ == "_FmuState"
                               else type(state).__name__)
            self.log_error(f"setFMUstate: the state is not a state of {type(self).__name__} (it is from {origin}): "
                     "ignored")
            return
        self.values[:] = content["values"]
        self.initialized = content["initialized"]
        self.terminated = content["terminated"]
        self.outputs_stale = content["outputs_stale"]
        self.communication_point = content["communication_point"]
        phase = self._settable_after if self.initialized or self.terminated else self._settable_before
        self._writable = {t: frozenset() for t in phase} if self.terminated else phase
        self._writable_real = self._writable["Real"]
        if content["package"] is not None:
            self.restore_package_state(content["package"])

    # Serialization (canSerializeFMUstate="false"). pythonfmu calls these on the class and
    # can return only OK or fmi2Fatal from them: log an Error on the state's instance and
    # write nothing (size 0); a state read back is refused by fmi2SetFMUstate.
    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        try:
            owner = state.owner() if callable(getattr(state, "owner", None)) else None
            if owner is not None:
                owner.log_error("fmi2SerializedFMUstateSize/fmi2SerializeFMUstate: not supported "
                          "(canSerializeFMUstate=\"false\"): size 0, nothing written")
        except Exception:
            pass
        return b""

    @staticmethod
    def _fmu_state_from_bytes(data):
        return _FmuState(None, None, None, None)   # refused by fmi2SetFMUstate, with a log line

    # --------------------------------------------------- hooks for subclasses
    def refused_step(self, time: float) -> str:
        """'' or why this and every later step is refused (a fault the slave latched)."""
        return ""

    def configure(self, parameters: dict) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def compute_outputs(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def advance(self, time: float, step_size: float):  # pragma: no cover - abstract
        raise NotImplementedError

    def package_state(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def restore_package_state(self, state) -> None:  # pragma: no cover - abstract
        raise NotImplementedError


def _also_note_start_time(method):
    """A slave's own setup_experiment, after the adapter's (the start of its time)."""
    @functools.wraps(method)
    def setup_experiment(self, start_time, stop_time, tolerance):
        self.communication_point = start_time
        return method(self, start_time, stop_time, tolerance)
    return setup_experiment

