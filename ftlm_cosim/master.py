"""Fixed-step co-simulation master over fmpy's FMU2Slave and FMU3Slave (Gauss-Seidel by default,
or Jacobi).

FMI 2.0 and FMI 3.0 components mix freely: what differs per version (raw calls,
initialization, setting parameters, log callbacks) is in ftlm_cosim.fmi_binding.

Algorithm (see docs/ssp.md): instantiate each FMU once; setupExperiment; apply
parameter values (SSD bindings, then a selected parameter set, then CLI
overrides); enter/exit initialization mode; then at each communication point
t_k = t0 + k*h:

1. evaluate components in an order derived from the FMUs' declared output
   dependencies: for each component, set the inputs whose sources are already
   evaluated, then read all its outputs (one fmi2GetReal);
2. set the remaining inputs (sources evaluated later, e.g. the controller's
   torque into a plant without direct feedthrough) (one fmi2SetReal);
3. record the row; 4. fmi2DoStep(t_k, h) on all components.

A cycle of direct feedthrough (algebraic loop) is reported before the run.

``coupling="jacobi"`` (``ftlm run --coupling jacobi``) steps the FMUs as libcosim and fmpy's
simulate_ssp do instead: every FMU steps with the inputs exchanged after the previous step,
then its outputs are read (a one-step delay through direct feedthrough; docs/ssp.md).

The steps themselves run in one compiled loop (ftlm_cosim/stepping.c through
ftlm_cosim.stepping), a block of rows per call; everything else is here.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ftlm_io.errors import FtlmError
from ftlm_io.options import check_numbers
from ssp.package import SSPPackage
from .fmi_binding import raw_fmi_function
from .result_writers import MemoryWriter, RowLayout, result_writer

__all__ = ["Simulation", "SimulationResult", "simulate", "parse_override", "experiment", "raw_fmi_function",
           "DEFAULT_STEP_SIZE", "COUPLINGS", "GAUSS_SEIDEL", "JACOBI"]

DEFAULT_STEP_SIZE = 1e-3
GAUSS_SEIDEL = "gauss-seidel"   # outputs read in dependency order before the step (our default)
JACOBI = "jacobi"               # outputs exchanged after the step, as libcosim and fmpy's simulate_ssp do
COUPLINGS = (GAUSS_SEIDEL, JACOBI)
FLUSH_ROWS = 1000
_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]   # fmi2Status; fmi3Status ends at fatal


def _status_label(status: int, fmi_version: int = 2) -> str:
    """The name of an FMI status, or "illegal status N" for a value the version's enum lacks."""
    defined = len(_STATUS) if fmi_version == 2 else len(_STATUS) - 1
    return _STATUS[status] if 0 <= status < defined else f"illegal status {status}"


@dataclass
class SimulationResult:
    output: Path | None
    columns: list[str]
    start_time: float
    stop_time: float
    step_size: float
    steps: int
    rows: int
    wall_time: float
    parameters: dict[str, object] = field(default_factory=dict)   # "component.variable" -> value applied
    data: np.ndarray | None = None   # rows x columns (time first) when no output file was given
    coupling: str = GAUSS_SEIDEL

    def __str__(self):
        where = f" -> {self.output}" if self.output else ""
        how = "" if self.coupling == GAUSS_SEIDEL else f", {self.coupling} coupling"
        return (f"simulated {self.start_time:g}..{self.stop_time:g} s, h = {self.step_size:g} s{how}, "
                f"{self.steps} steps, {len(self.columns) - 1} signals, {self.wall_time:.2f} s wall{where}")


def parse_override(text: str) -> tuple[str, str]:
    """'component.variable=value' -> ('component.variable', 'value')."""
    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not sep or not name or not value or "." not in name or name.startswith(".") or name.endswith("."):
        raise FtlmError(f"--set {text!r}: expected component.variable=value")
    return name, value


def _read_dependencies(unzipdir: Path, md, where: str) -> dict[str, list[str] | None]:
    """output name -> list of input names it depends on directly (None: depends on all inputs)."""
    from ssp.schema import parse_xml

    tree = parse_xml(Path(unzipdir) / "modelDescription.xml", f"{where}: modelDescription.xml")
    variables = md.modelVariables
    deps: dict[str, list[str] | None] = {}
    inputs = {v.name for v in variables if v.causality == "input"}
    if md.fmiVersion.startswith("3."):
        # FMI 3.0: <Output valueReference=... dependencies="value references">
        by_vr = {v.valueReference: v for v in variables}

        def referenced(text, what):
            try:
                return by_vr[int(text)]
            except (TypeError, ValueError, KeyError):
                raise FtlmError(f"{where}: modelDescription.xml: ModelStructure/Output {what} {text!r} is not "
                                "the value reference of a variable") from None

        for u in tree.getroot().findall("ModelStructure/Output"):
            out = referenced(u.get("valueReference"), "valueReference")
            if out.causality != "output":
                raise FtlmError(f"{where}: modelDescription.xml: ModelStructure/Output valueReference "
                                f"{u.get('valueReference')} is {out.name}, causality {out.causality}, not an output")
            attr = u.get("dependencies")
            deps[out.name] = None if attr is None else [
                n for n in (referenced(r, f"(output {out.name}) dependency").name for r in attr.split()) if n in inputs]
        for v in variables:   # an output that is not listed: assume it depends on every input (FMI default)
            if v.causality == "output" and v.name not in deps:
                deps[v.name] = None
        return deps

    def variable(text, what):
        # FMI indices are 1-based positions in ModelVariables: 0 and -1 must not wrap around
        try:
            i = int(text)
        except (TypeError, ValueError):
            i = None
        if i is None or not 1 <= i <= len(variables):
            raise FtlmError(f"{where}: modelDescription.xml: ModelStructure/Outputs/Unknown {what} {text!r} is not "
                            f"an index of ModelVariables (1..{len(variables)})")
        return variables[i - 1]

    for u in tree.getroot().findall("ModelStructure/Outputs/Unknown"):
        out = variable(u.get("index"), "index")
        if out.causality != "output":
            raise FtlmError(f"{where}: modelDescription.xml: ModelStructure/Outputs/Unknown index {u.get('index')} "
                            f"is {out.name}, causality {out.causality}, not an output")
        attr = u.get("dependencies")
        if attr is None:
            deps[out.name] = None
        else:
            names = [variable(i, f"(output {out.name}) dependency").name for i in attr.split()]
            deps[out.name] = [n for n in names if n in inputs]
    for v in variables:   # an output that is not listed: assume it depends on every input (FMI default)
        if v.causality == "output" and v.name not in deps:
            deps[v.name] = None
    return deps


class _Log:
    """The log messages of one FMU instance (see ftlm_cosim.fmu_log for the routing).

    Messages at status warning or worse are also echoed to stderr, prefixed
    with the component's name; the last error explains a failed call.
    """

    def __init__(self, name, fmi_version=2):
        from .fmu_log import callbacks

        self.name = name
        self.fmi_version = fmi_version
        self.errors: list[str] = []
        self.callbacks, self.key = callbacks(self._receive) if fmi_version == 2 else (None, None)

    def fmi3_message(self, environment, status, category, message):
        """FMI 3.0 log callback (fmi3LogMessageCallback): the message arrives formatted."""
        self._receive(status, message.decode("utf-8", "replace") if message else "")

    def _receive(self, status, text):
        label = _status_label(status, self.fmi_version)
        if status >= 3 or label.startswith("illegal"):
            self.errors.append(text)
        if status != 0:
            sys.stderr.write(f"ftlm: {self.name}: [{label}] {text}\n")

    def take_error(self) -> str:
        """The last error logged since the previous call, or ''."""
        text = self.errors[-1] if self.errors else ""
        self.errors.clear()
        return text

    def close(self):
        from .fmu_log import release

        if self.key is not None:
            release(self.key)


class _Comp:
    """Per-component run-time data (value references, buffer slices, raw FMI functions)."""

    def __init__(self, spec, fmu, unzipdir, log, fmi_version=2):
        from .fmi_binding import raw_calls

        self.spec = spec
        self.name = spec.name
        self.fmu = fmu
        self.unzipdir = unzipdir
        self.log = log
        self.fmi_version = fmi_version
        # the FMI functions the compiled loop calls, by address (ftlm_cosim.fmi_binding)
        self.get_real, self.set_real, self.do_step = raw_calls(fmu, fmi_version)
        self.failed = 0     # worst status of a failed call since the last successful reset: 3 error, 4 fatal


def _safe_folder_name(name: str) -> str:
    return "".join(ch if ch.isascii() and (ch.isalnum() or ch in "_-") else "_" for ch in name)[:64]


# Ctrl-C (and, under the ftlm command, SIGTERM) during a run. A Python FMU (pythonfmu) runs
# its code in our interpreter, so a KeyboardInterrupt raised at an arbitrary point lands inside
# an FMU's doStep/setReal/getReal half the time: pythonfmu turns it into fmi2Fatal; and a native
# FMU inside a long doStep never returns to Python at all. So the compiled loop runs on a thread
# of its own and the main thread, which receives the signals, only watches it (_Interrupts):
# the first signal sets the loop's stop flag, which it reads before each step (a safe point
# between FMI calls: the rows so far are flushed, KeyboardInterrupt for SIGINT, Terminated,
# a KeyboardInterrupt too, for SIGTERM, ftlm_io.signals). If the loop has not stopped within
# GRACE_SECONDS (an FMU hangs in a call), or at a second signal, the run is abandoned: the rows
# recorded so far are kept as the partial result, no FMI function is called again, and the
# interrupt raised carries ``abandoned = True`` (the ftlm command then exits with os._exit,
# because the thread inside the FMU can never be joined).
GRACE_SECONDS = 0.5
_POLL_SECONDS = 0.05


class _Interrupts:
    """The signals of one run and the run's stepping thread (see above)."""

    def __init__(self, deferred):
        self.deferred = deferred   # signal number -> (the handler it had, the exception it means)
        self.pending = None        # the exception class of the first signal
        self.first_at = None
        self.again = False         # a second signal: abandon at once
        self.plan = None           # the running loop's plan (its stop flag)
        self.lock = threading.Lock()   # held by the stepping thread while it hands rows over
        self.abandoned = False
        self.in_loop = False       # the stepping thread is inside ftlm_step_block

    def handler(self, signum, frame):
        if self.pending is None:
            self.pending = self.deferred[signum][1]
            self.first_at = _time.monotonic()
        else:
            self.again = True
        if self.plan is not None:
            self.plan.stop = 1

    def interrupt(self, abandoned=False):
        error = self.pending()
        error.abandoned = abandoned
        return error


@contextlib.contextmanager
def _deferred_interrupts():
    """An _Interrupts while the run steps (None where signals are not ours to defer)."""
    from ftlm_io.signals import Terminated, raise_terminated

    if threading.current_thread() is not threading.main_thread():
        yield None
        return
    # only the default handlers are replaced: sweep workers ignore SIGINT, a host program may
    # have its own; SIGTERM is deferred only where ftlm made it an interrupt
    deferred = {}
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        deferred[signal.SIGINT] = (signal.default_int_handler, KeyboardInterrupt)
    if signal.getsignal(signal.SIGTERM) is raise_terminated:
        deferred[signal.SIGTERM] = (raise_terminated, Terminated)
    if not deferred:
        yield None
        return
    interrupts = _Interrupts(deferred)
    for signum in deferred:
        signal.signal(signum, interrupts.handler)
    try:
        yield interrupts
        if interrupts.pending is not None:   # a signal during the last block
            raise interrupts.interrupt()
    finally:
        for signum, (original, _) in deferred.items():
            signal.signal(signum, original)


def _status_error(comp, func, status, t):
    from .fmi_binding import call_name

    # remembered for the clean-up: after fmi2Error the FMU may only be reset or freed,
    # after fmi2Fatal not called at all (FMI 2.0, section 2.1.3; the same in FMI 3.0)
    version = getattr(comp, "fmi_version", 2)
    func = call_name(version, func)
    label = _status_label(status, version)
    # an illegal status is treated as fmi2Error: the FMU is broken, only reset or free it
    worst = 3 if label.startswith("illegal") else status
    if worst >= 3 and worst > comp.failed:
        comp.failed = worst
    reason = comp.log.take_error()
    error = FtlmError(f"component {comp.name}: {func} returned {label} at t = {t:.9g} s"
                      + (f": {reason}" if reason else ""))
    error.time = t   # the communication point of the failed call (ftlm_batch records it)
    return error


class _Progress:
    """The progress line of an interactive run, at most every half second."""

    def __init__(self, t0, t_end):
        self.t0, self.t_end = t0, t_end
        self.last = _time.monotonic()

    def show(self, t):
        now = _time.monotonic()
        if now - self.last > 0.5:
            self.last = now
            span = self.t_end - self.t0
            sys.stderr.write(f"\rftlm: t = {t:.3f} / {self.t_end:g} s ({100 * (t - self.t0) / span:3.0f} %)")
            sys.stderr.flush()


class Simulation:
    """Reusable in-process simulation of one SSP: instantiate once, run many times.

    >>> with Simulation("build/FTLM.ssp") as sim:
    ...     r1 = sim.run(stop_time=1.0)
    ...     r2 = sim.run(stop_time=1.0, overrides={"controller.K11_1": 30})
    """

    def __init__(self, ssp, signals: list[str] | None = None):
        self._own_package = not isinstance(ssp, SSPPackage)
        self.package = SSPPackage(ssp) if self._own_package else ssp
        self._comps: list[_Comp] = []
        self._runs = 0
        self._abandoned = False   # a run was given up with its stepping thread inside an FMU
        self.last_partial = None   # where the last failed run kept its rows (None: nowhere)
        try:
            self._setup(signals)
        except BaseException:
            self.close()
            raise

    # -- construction ----------------------------------------------------------------------
    def _setup(self, signals):
        from fmpy import platform, platform_tuple, sharedLibraryExtension

        from .fmi_binding import fmi_major, instantiate

        pkg = self.package
        for c in pkg.connections:
            t = pkg.components[c.start_element].connectors[c.start_connector].type
            if t != "Real":
                raise FtlmError(f"connection {c}: only Real connections are supported by the master (got {t})")
        self._deps = {}
        order_names = list(pkg.components)
        unzipdirs = {}
        for i, name in enumerate(order_names):
            spec = pkg.components[name]
            # our own safe_extract (limits, no traversal, no symlinks), not fmpy.extract; the
            # folder is named by position (a component name is untrusted text: "../x")
            unzipdir = pkg.root / ".fmus" / f"{i}_{_safe_folder_name(name)}"
            folder = platform_tuple if fmi_major(spec.model_description) == 3 else platform
            pkg.extract_component(name, unzipdir, binaries=folder)
            # the library fmpy will dlopen must be a file inside this FMU's folder (the package
            # checked the modelIdentifier; this also covers what the extraction produced)
            identifier = spec.model_description.coSimulation.modelIdentifier
            library = (unzipdir / "binaries" / folder / f"{identifier}{sharedLibraryExtension}").resolve()
            if not library.is_relative_to(unzipdir.resolve()) or not library.is_file():
                raise FtlmError(f"component {name}: {spec.source} has no library binaries/{folder}/"
                                f"{identifier}{sharedLibraryExtension} inside the FMU")
            unzipdirs[name] = unzipdir
            self._deps[name] = _read_dependencies(unzipdir, spec.model_description, f"component {name}")
        self._order = self._evaluation_order()

        for name in order_names:
            spec = pkg.components[name]
            md = spec.model_description
            unzipdir = unzipdirs[name]
            version = fmi_major(md)
            log = _Log(name, version)
            try:
                fmu = instantiate(md, unzipdir, name, log)
            except Exception as e:
                log.close()
                raise FtlmError(f"component {name}: cannot instantiate {spec.source}: {e}") from None
            self._comps.append(_Comp(spec, fmu, unzipdir, log, version))
        self._by_name = {c.name: c for c in self._comps}
        self._build_buffers(signals)

    def _evaluation_order(self) -> list[str]:
        """Topological order of the components; FtlmError on an algebraic loop."""
        pkg = self.package
        # variable-level graph: (comp, output) -> (comp2, output2) when comp.output feeds an
        # input of comp2 that output2 depends on directly
        def feeds(c):
            return pkg.components[c.end_element].connectors[c.end_connector]

        succ: dict[tuple[str, str], list[tuple[tuple[str, str], str]]] = {}
        comp_edges: dict[str, set[str]] = {n: set() for n in pkg.components}
        # Only outputs that a connection reads order the components: an output read by none (the
        # plant's tau_applied, which follows its tau at once) feeds nothing, so it makes no loop
        # and does not put its component after the source of that input; it is recorded as the
        # component answers in its turn (the plant's: the torque held over the last step).
        read = {(c.start_element, c.start_connector) for c in pkg.connections}
        for c in pkg.connections:
            deps = self._deps[c.end_element]
            for out, dl in deps.items():
                if dl is None:
                    dl = [v.name for v in pkg.components[c.end_element].variables.values() if v.causality == "input"]
                if c.end_connector in dl and (c.end_element, out) in read:
                    succ.setdefault((c.start_element, c.start_connector), []).append(
                        ((c.end_element, out), f"{c.end_element}.{c.end_connector}"))
                    comp_edges[c.start_element].add(c.end_element)
        # cycle detection on the variable graph (iterative DFS, deterministic)
        WHITE, GREY, BLACK = 0, 1, 2
        colour: dict = {}
        for start in sorted(succ):
            if colour.get(start):
                continue
            stack = [(start, iter(succ.get(start, [])))]
            path = [start]
            via = []
            colour[start] = GREY
            while stack:
                node, it = stack[-1]
                nxt = next(it, None)
                if nxt is None:
                    colour[node] = BLACK
                    stack.pop()
                    path.pop()
                    if via:
                        via.pop()
                    continue
                target, through = nxt
                if colour.get(target) == GREY:
                    i = path.index(target)
                    parts = []
                    cyc_nodes = path[i:]
                    cyc_via = via[i:] + [through]
                    for n, v in zip(cyc_nodes, cyc_via):
                        parts.append(f"{n[0]}.{n[1]} -> {v}")
                    raise FtlmError("algebraic loop (cycle of direct feedthrough): "
                                    + " -> ".join(parts) + f" -> {target[0]}.{target[1]}")
                if not colour.get(target):
                    colour[target] = GREY
                    stack.append((target, iter(succ.get(target, []))))
                    path.append(target)
                    via.append(through)
        # component order (Kahn, SSD order as tie-break)
        names = list(pkg.components)
        indeg = {n: 0 for n in names}
        for a, bs in comp_edges.items():
            for b in bs:
                if a != b:
                    indeg[b] += 1
        order, ready = [], [n for n in names if indeg[n] == 0]
        while ready:
            n = ready.pop(0)
            order.append(n)
            for b in sorted(comp_edges[n], key=names.index):
                if b != n:
                    indeg[b] -= 1
                    if indeg[b] == 0:
                        ready.append(b)
                        ready.sort(key=names.index)
        self._order_problem = None
        if len(order) != len(names) or any(a in bs for a, bs in comp_edges.items()):
            # Gauss-Seidel would have to read some outputs of a component before others; Jacobi
            # reads every output after the step and needs no order: it runs in SSD order
            rest = [n for n in names if n not in order] or [a for a, bs in comp_edges.items() if a in bs]
            self._order_problem = ("components " + ", ".join(rest) + " feed each other through direct "
                                   "feedthrough without a variable-level loop; per-output evaluation is not "
                                   "supported by Gauss-Seidel coupling (--coupling jacobi runs it)")
            return names
        return order

    def _build_buffers(self, signals):
        pkg = self.package
        pos = {n: i for i, n in enumerate(self._order)}
        ny = nu = 0
        y_index: dict[tuple[str, str], int] = {}
        for name in self._order:
            c = self._by_name[name]
            outs = [k for k in c.spec.connectors.values() if k.kind == "output" and k.type == "Real"]
            c.y_names = [k.name for k in outs]
            c.y_off, c.ny = ny, len(outs)
            for i, k in enumerate(outs):
                y_index[(name, k.name)] = ny + i
            ny += len(outs)
        driven = {(cn.end_element, cn.end_connector): cn for cn in pkg.connections}
        for name in self._order:
            c = self._by_name[name]
            ins = [k for k in c.spec.connectors.values() if k.kind == "input" and k.type == "Real"
                   and (name, k.name) in driven]
            early = [k for k in ins if pos[driven[(name, k.name)].start_element] < pos[name]]
            late = [k for k in ins if k not in early]
            c.u_off = nu
            c.u_names = [k.name for k in early + late]
            c.n1, c.n2 = len(early), len(late)
            conns = [driven[(name, k.name)] for k in early + late]
            c.src = np.array([y_index[(cn.start_element, cn.start_connector)] for cn in conns], dtype=np.intp)
            c.fac = np.array([cn.factor for cn in conns], dtype=float)
            c.ofs = np.array([cn.offset for cn in conns], dtype=float)
            c.identity = bool(np.all(c.fac == 1.0) and np.all(c.ofs == 0.0))
            nu += len(conns)
        # One state vector X = [time, Y (all outputs), U (all inputs)]: FMUs read from and
        # write into views of it, and recording a row is one copy of X (the columns the
        # user chose are selected per block of rows, when the block is written).
        self._X = np.zeros(1 + ny + nu)
        self._Y = self._X[1:1 + ny]
        self._U = self._X[1 + ny:]
        self._nx = 1 + ny + nu
        for c in self._comps:
            var = c.spec.variables
            c.vr_out = (ctypes.c_uint * max(c.ny, 1))(*[var[n].valueReference for n in c.y_names])
            # all inputs, the n1 set before the outputs are read, then the n2 after (Gauss-Seidel)
            c.vr_in = (ctypes.c_uint * max(c.n1 + c.n2, 1))(*[var[n].valueReference for n in c.u_names])
            # c.component is the c_void_p of the instance, not an int (a pointer cut to a C int segfaults)
            c.component = ctypes.c_void_p(c.fmu.component)

        # recorded signals: (column name, source array, index) ; default every Real in/out connector
        available: dict[str, tuple[str, int]] = {}
        constants: dict[str, float] = {}
        for name in pkg.components:
            c = self._by_name[name]
            for k in c.spec.connectors.values():
                if k.type != "Real" or k.kind not in ("input", "output"):
                    continue
                col = f"{name}.{k.name}"
                if k.kind == "output":
                    available[col] = ("Y", c.y_off + c.y_names.index(k.name))
                elif k.name in c.u_names:
                    available[col] = ("U", c.u_off + c.u_names.index(k.name))
                else:
                    start = c.spec.variables[k.name].start
                    constants[col] = float(start) if start is not None else 0.0
                    available[col] = ("C", len(constants) - 1)
        if signals is None:
            chosen = list(available)
        else:
            chosen = []
            for s in signals:
                if s not in available:
                    raise FtlmError(f"--signals: {s!r} is not a Real input/output connector "
                                    f"('component.connector'); e.g. {next(iter(available), 'none')}")
                if s in chosen:   # two columns with one name: fmpy cannot read the CSV back
                    raise FtlmError(f"--signals: {s!r} is given twice")
                chosen.append(s)
        self.columns = ["time"] + chosen
        self._constants = np.array(list(constants.values()), dtype=float)
        # column j of the output = column col_index[j] of a recorded row [X, constants]
        base = {"Y": 1, "U": 1 + ny, "C": self._nx}
        self._col_index = np.array([0] + [base[available[s][0]] + available[s][1] for s in chosen], dtype=np.intp)

    # -- parameters ------------------------------------------------------------------------
    def _collect_parameters(self, parameter_set, overrides) -> dict[tuple[str, str], object]:
        """Every value to set: SSD bindings, then the parameter set, then ``overrides``; each
        checked against its variable's type (ssp.values) and not on a connected input."""
        pkg = self.package
        values: dict[tuple[str, str], object] = {}
        origin: dict[tuple[str, str], str] = {}
        for k, p in pkg.parameter_values.items():
            values[k], origin[k] = p.value, f"{pkg.path.name}: the SSD's parameter binding"
        for k, p in pkg.parameter_set_values(parameter_set).items():
            values[k], origin[k] = p.value, f"parameter set {parameter_set}"
        for name, value in (overrides or {}).items():
            key = pkg.resolve_parameter(name, None, f"--set {name}")
            var = pkg.components[key[0]].variables[key[1]]
            values[key], origin[key] = _convert_override(var, value, name), f"--set {name}"
        driven = {(c.end_element, c.end_connector): c for c in pkg.connections}
        for key in values:
            if key in driven:
                raise FtlmError(f"{origin[key]}: {key[0]}.{key[1]} is an input driven by the connection "
                                f"{driven[key]}: a value set on it would be overwritten at every step")
        return values

    def _apply_parameters(self, values):
        from .fmi_binding import set_start_value

        for (cname, vname), value in values.items():
            c = self._by_name[cname]
            var = c.spec.variables[vname]
            where = f"component {cname}, variable {vname}"
            if var.variability == "constant":
                raise FtlmError(f"{where}: variability 'constant' cannot be set")
            if var.causality not in ("parameter", "input") and var.initial not in ("exact", "approx"):
                raise FtlmError(f"{where}: causality {var.causality!r} / initial {var.initial!r} cannot be set before initialization")
            try:
                set_start_value(c.fmu, c.fmi_version, var, value, where)
            except FtlmError:
                raise
            except Exception as e:
                raise FtlmError(f"{where}: setting {value!r} failed: {e}") from None

    # -- running ---------------------------------------------------------------------------
    def run(self, stop_time=None, step_size=None, parameter_set=None, overrides=None, output=None,
            progress=False, start_time=None, flush_rows=FLUSH_ROWS, coupling=None, force=False) -> SimulationResult:
        """One run. ``coupling``: ``"gauss-seidel"`` (default, None) or ``"jacobi"``
        (docs/ssp.md, "Coupling")."""
        pkg = self.package
        coupling = GAUSS_SEIDEL if coupling is None else coupling
        if coupling not in COUPLINGS:
            raise FtlmError(f"coupling {coupling!r}: expected one of {', '.join(COUPLINGS)}")
        if coupling == GAUSS_SEIDEL and self._order_problem:
            raise FtlmError(self._order_problem)
        kind = "memory" if output is None else ("parquet" if Path(output).suffix.lower() == ".parquet" else "csv")
        t0, t_end, h, n_steps = experiment(pkg, start_time, stop_time, step_size, len(self.columns), kind, force)
        ns = nanosecond_clock(t0, h, t_end) if coupling == JACOBI else None
        if ns is not None:   # counted on the clock the loop will use
            n_steps = step_count(t0, t_end, h, lambda k: (ns[0] + k * ns[1]) / 1e9)
        values = self._collect_parameters(parameter_set, overrides)   # validates names before any FMI call

        wall0 = _time.perf_counter()
        if self._abandoned:
            raise FtlmError("an earlier run of this Simulation was abandoned while an FMU was inside a call "
                            "(interrupted): its FMUs cannot be used again (open a new Simulation)")
        fatal = [c.name for c in self._comps if c.failed >= 4]
        if fatal:
            raise FtlmError(f"component {', '.join(fatal)}: returned fatal in an earlier run; "
                            "the FMU cannot be used again (open a new Simulation)")
        if self._runs:
            for c in self._comps:
                self._check(c, "fmi2Reset", c.fmu.reset, t0)
                c.failed = 0
        self._runs += 1
        from .fmi_binding import setup_and_enter_initialization

        for c in self._comps:
            if c.fmi_version == 2:
                try:
                    c.fmu.setupExperiment(startTime=t0, stopTime=t_end)
                except Exception as e:
                    raise FtlmError(f"component {c.name}: fmi2SetupExperiment failed at t = {t0:.9g} s: {e}") from None
        self._apply_parameters(values)
        for c in self._comps:
            if c.fmi_version == 2:
                self._check(c, "fmi2EnterInitializationMode", c.fmu.enterInitializationMode, t0)
            else:   # FMI 3.0: the start and stop time go with fmi3EnterInitializationMode
                self._check(c, "fmi2EnterInitializationMode",
                            lambda c=c: setup_and_enter_initialization(c.fmu, 3, t0, t_end), t0)
        for c in self._comps:
            self._check(c, "fmi2ExitInitializationMode", c.fmu.exitInitializationMode, t0)
            # An FMU may log an error yet return OK (pythonfmu cannot return
            # fmi2Error from initialization): an error logged is a failure.
            reason = c.log.take_error()
            if reason:
                raise FtlmError(f"component {c.name}: initialization failed: {reason}")

        layout = RowLayout(self._nx, self._constants, self._col_index, max(1, int(flush_rows)))
        writer = (result_writer(output, self.columns, layout, inputs=[pkg.path]) if output is not None
                  else MemoryWriter(self.columns, layout))
        show = progress and sys.stderr.isatty()
        ok = False
        try:
            with _deferred_interrupts() as interrupts:
                self._step(t0, t_end, h, n_steps, writer, show, coupling == JACOBI, interrupts)
            ok = True
        finally:
            if show:
                sys.stderr.write("\n")
            try:
                writer.close(ok)
            finally:
                # also when closing fails (a write of the last rows): the rows kept so far
                kept = writer.path
                self.last_partial = kept if kept is not None and kept != getattr(writer, "final", None) else None
            for c in self._comps:
                if c.failed or self._abandoned:   # after fmi2Error / fmi2Fatal, fmi2Terminate is not allowed
                    continue
                try:
                    c.fmu.terminate()
                except Exception:
                    pass
        return SimulationResult(
            output=writer.path, columns=list(self.columns), start_time=t0, stop_time=t_end, step_size=h,
            steps=n_steps, rows=writer.rows, wall_time=_time.perf_counter() - wall0,
            parameters={f"{a}.{b}": v for (a, b), v in values.items()},
            data=writer.data() if isinstance(writer, MemoryWriter) else None, coupling=coupling)

    @staticmethod
    def _check(c, fn, call, t):
        from .fmi_binding import call_name

        try:
            result = call()
        except Exception as e:
            status = getattr(e, "status", None)
            if isinstance(status, int):
                raise _status_error(c, fn, status, t) from None
            raise FtlmError(f"component {c.name}: {call_name(c.fmi_version, fn)} failed at t = {t:.9g} s: {e}") from None
        # fmpy raises only for a status above warning: a negative one comes back as the result
        # (fmpy's FMI 2.0 wrappers return the status; its FMI 3.0 ones return None)
        if isinstance(result, int) and not isinstance(result, bool) and result not in (0, 1):
            raise _status_error(c, fn, result, t)

    def _plan(self, t0, t_end, h, n_steps, jacobi):
        """The run as stepping.c's plan (ftlm_cosim.stepping): the components in evaluation order."""
        from .stepping import Component, Plan, address

        comps = [self._by_name[n] for n in self._order]
        table = (Component * len(comps))()
        for entry, c in zip(table, comps):
            entry.fmi_version = c.fmi_version
            entry.instance = c.component.value
            entry.get_real, entry.set_real, entry.do_step = (address(c.get_real), address(c.set_real),
                                                            address(c.do_step))
            entry.ny, entry.vr_out, entry.y_off = c.ny, ctypes.addressof(c.vr_out), c.y_off
            entry.n1, entry.n2, entry.vr_in, entry.u_off = c.n1, c.n2, ctypes.addressof(c.vr_in), c.u_off
            entry.src, entry.factor, entry.offset = c.src.ctypes.data, c.fac.ctypes.data, c.ofs.ctypes.data
            entry.identity = int(c.identity)
        plan = Plan(ncomp=len(comps), comps=table, X=self._X.ctypes.data, nx=self._nx, ny=len(self._Y),
                    jacobi=int(jacobi), t0=t0, t_end=t_end, h=h, n_steps=n_steps, k=0, t=t0)
        if jacobi:
            # libcosim's clock: integer nanoseconds, t_k = (t0 + k h in ns) / 1e9 as a double, so the
            # times and step sizes handed to the FMUs are libcosim's to the bit (time.hpp)
            ns = nanosecond_clock(t0, h, t_end)
            plan.nanoseconds = int(ns is not None)
            plan.t0_ns, plan.h_ns = ns if ns is not None else (0, 0)
        return plan, comps, table

    def _step(self, t0, t_end, h, n_steps, writer, show, jacobi, interrupts=None):
        """All communication steps, a block of rows at a time, in the compiled loop (stepping.c).

        Gauss-Seidel (default): at each t_k, every component in evaluation order gets the inputs
        whose sources are already evaluated, then its outputs are read; then the remaining inputs
        are set; the row is recorded; every FMU steps to t_k+1 = t0 + (k+1) h (the last step ends
        exactly at the stop time).

        Jacobi (``--coupling jacobi``), the fixed-step algorithm of libcosim (fixed_step_algorithm.cpp,
        slave_simulator.cpp) and of fmpy's simulate_ssp: the outputs are read once after
        initialization; then per step every FMU gets all its inputs from the outputs read last
        (fmi2SetReal), the row is recorded, every FMU steps (fmi2DoStep), then all outputs are read
        (fmi2GetReal). So a direct-feedthrough output (the controller's torque) computed from the
        inputs at t_k reaches its consumer at t_k+1: a one-step delay. The row at t_k holds the
        outputs read after the step to t_k and the inputs of the step from t_k. Times on libcosim's
        integer-nanosecond clock where h and t0 are whole nanoseconds.

        A call returning anything but OK or warning ends the run: the rows up to it are kept (a
        failed fmi2DoStep from t_k after row k; a failed get/set at t_k before it), and the error
        names the component, the function, the status, t and the FMU's last logged error.

        With ``interrupts`` (signals deferred, see _Interrupts) the loop runs on a thread of its
        own, watched by this one.
        """
        from .stepping import library

        lib = library()
        plan, comps, table = self._plan(t0, t_end, h, n_steps, jacobi)
        progress = _Progress(t0, t_end) if show else None
        if interrupts is None:   # signals are not ours (not the main thread, a host's handler)
            self._step_blocks(lib, plan, comps, writer, progress, None)
            return
        interrupts.plan = plan
        if interrupts.pending is not None:   # a signal before the loop started
            plan.stop = 1
        outcome = []

        def stepping():
            try:
                self._step_blocks(lib, plan, comps, writer, progress, interrupts)
            except BaseException as error:   # handed to the main thread, which raises it
                outcome.append(error)

        thread = threading.Thread(target=stepping, name="ftlm-stepping", daemon=True)
        thread.start()
        while True:
            thread.join(_POLL_SECONDS)
            if not thread.is_alive():
                break
            if interrupts.pending is not None and (
                    interrupts.again or _time.monotonic() - interrupts.first_at > GRACE_SECONDS):
                self._abandon(plan, writer, interrupts)
                raise interrupts.interrupt(abandoned=True)
        if outcome:
            raise outcome[0]

    def _step_blocks(self, lib, plan, comps, writer, progress, interrupts):
        """ftlm_step_block until the run ends; on the stepping thread when ``interrupts``."""
        from .stepping import BLOCK_FULL, CALL_NAMES, FAILED, STOPPED

        lock = interrupts.lock if interrupts is not None else contextlib.nullcontext()
        state = ctypes.c_int()
        while True:
            with lock:
                if interrupts is not None and interrupts.abandoned:
                    return
                rows, room, stride = writer.room()
                if interrupts is not None:
                    plan.recorded = 0   # not the last call's count, should the run be abandoned now
                    interrupts.in_loop = True
            n = lib.ftlm_step_block(ctypes.byref(plan), rows, room, stride, ctypes.byref(state))
            with lock:
                if interrupts is not None:
                    if interrupts.abandoned:   # the main thread kept the rows and ended the run
                        return
                    interrupts.in_loop = False
                writer.advance(n)
            if state.value == FAILED:
                c = comps[plan.fail_component]
                if plan.terminated:
                    c.log.errors.append(f"the FMU requested terminateSimulation at t = {plan.terminate_time!r}")
                raise _status_error(c, CALL_NAMES[plan.fail_call], plan.fail_status, plan.fail_time)
            if state.value == STOPPED:   # a safe point: between FMI calls, every row handed over
                raise interrupts.interrupt()
            if state.value != BLOCK_FULL:
                return
            if progress is not None:
                progress.show(plan.t)

    def _abandon(self, plan, writer, interrupts):
        """End a run whose stepping thread does not come back from an FMU: keep the rows it
        recorded, and never call an FMI function of this Simulation again (the thread may be
        inside any of them)."""
        self._abandoned = True
        got = interrupts.lock.acquire(timeout=GRACE_SECONDS)   # the thread may be handing rows over
        try:
            interrupts.abandoned = True
            if got and interrupts.in_loop:
                writer.advance(plan.recorded)   # complete rows of the call that does not return
        finally:
            if got:
                interrupts.lock.release()

    def close(self):
        abandoned = getattr(self, "_abandoned", False)
        for c in getattr(self, "_comps", []):
            if abandoned:   # a thread may still be inside the FMU: no call, and its log callback stays
                continue
            if c.failed < 4:   # after fmi2Fatal no FMI function may be called, not even this one
                try:
                    c.fmu.freeInstance()  # fmpy also unloads the library here: once is all
                except Exception:
                    pass
            c.log.close()
        self._comps = []
        if self._own_package and getattr(self, "package", None) is not None:
            self.package.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def experiment(pkg, start_time=None, stop_time=None, step_size=None, values_per_step=0, output_format="memory",
               force=False) -> tuple[float, float, float, int]:
    """(t0, t_end, h, number of steps), every value checked before use (ftlm_io.options.check_numbers):
    finite, in order, a step count no larger than MAX_STEPS (--stop-time 1e308, --step-size
    5e-324 or a start time of -1e308 would overflow it), with ``values_per_step`` the result's
    estimated size (refused above the limit unless ``force``), and steps the clock can resolve
    (:func:`step_count`)."""
    def number(value, what):
        try:
            x = float(value)
        except (TypeError, ValueError, OverflowError):
            raise FtlmError(f"{what} {value!r} is not a number") from None
        if not math.isfinite(x):
            raise FtlmError(f"{what} {value!r} must be a finite number")
        return x

    t0 = number(pkg.start_time if start_time is None else start_time, "start time")
    if stop_time is not None:
        t_end = number(stop_time, "stop time")
    else:
        t_end = number(pkg.stop_time, "stop time") if pkg.stop_time is not None else t0 + 1.0
    h = step_size if step_size is not None else (pkg.step_size or DEFAULT_STEP_SIZE)
    try:
        h = float(h)
    except (TypeError, ValueError):
        h = math.nan
    check_numbers(labelled=False, start_time=t0, stop_time=t_end, step_size=h,
                  values_per_step=values_per_step, output_format=output_format, force=force)
    spacing = math.ulp(max(abs(t0), abs(t_end)))
    if h < CLOCK_RESOLUTION_ULPS * spacing:
        raise FtlmError(f"step size {h!r} s is below the resolution of the clock between {t0!r} and {t_end!r} s: "
                        f"doubles there are {spacing:.3g} s apart and a step must be at least "
                        f"{CLOCK_RESOLUTION_ULPS} times that ({CLOCK_RESOLUTION_ULPS * spacing:.3g} s) for "
                        "t0 + k h to advance evenly; choose a larger step size or a start time nearer 0")
    return t0, t_end, h, step_count(t0, t_end, h)


# a step must span this many doubles at the run's largest time (else t0 + k h advances unevenly)
CLOCK_RESOLUTION_ULPS = 64


def plain_clock(t0, h):
    """The master's clock: t_k = t0 + k h, computed (one multiplication, one addition), not accumulated."""
    return lambda k: t0 + k * h


def nanosecond_clock(t0, h, t_end):
    """libcosim's clock (Jacobi coupling) as (t0_ns, h_ns): t_k = (t0_ns + k h_ns) / 1e9, or None
    when t0 and h are not whole nanoseconds or the times up to t_end (and two steps beyond) in ns
    are not exact in a double (docs/ssp.md)."""
    h_ns, t0_ns = round(h * 1e9), round(t0 * 1e9)
    if (h_ns > 0 and h_ns / 1e9 == h and t0_ns / 1e9 == t0
            and abs(t0_ns) + ((t_end - t0) / h + 2) * h_ns < 2 ** 53):
        return t0_ns, h_ns
    return None


def step_count(t0, t_end, h, clock=None) -> int:
    """The number of communication steps from t0 to t_end on ``clock`` (k -> t_k; default
    :func:`plain_clock`): the smallest n >= 1 whose t_n reaches t_end within rounding,
    ``t_n >= t_end - tolerance`` with tolerance = 4 doubles at the run's largest time + 1e-9 h.

    The last step ends exactly at t_end (from t_n-1, which is below t_end by more than the
    tolerance): it is never of size 0 or a rounding residue, and a stop time that is not a
    multiple of h gets one shorter last step. Counted on the times the loop computes, not on
    (t_end - t0) / h, whose rounding at a large t0 (1000.03691 - 1000 = 0.0369100000000344)
    would add a step of size 0."""
    time_at = plain_clock(t0, h) if clock is None else clock
    tolerance = 4 * math.ulp(max(abs(t0), abs(t_end))) + h * 1e-9
    reached = t_end - tolerance
    n = max(1, math.ceil((t_end - t0) / h - 1e-9))   # within a step or two of the answer
    while n > 1 and time_at(n - 1) >= reached:
        n -= 1
    while time_at(n) < reached:
        n += 1
    return n


def _convert_override(var, value, name):
    """An override (text from --set, or a number from a sweep) as a value of ``var``'s type,
    or one FtlmError: nothing is truncated, wrapped or coerced (ssp.values)."""
    from ssp.values import fit_value, parse_value

    where = f"--set {name}={value}" if isinstance(value, str) else f"--set {name}"
    if isinstance(value, str):
        value = parse_value(var, value, where)
    return fit_value(var, value, where)


def simulate(ssp_path, stop_time=None, step_size=None, parameter_set=None, overrides=None, output=None,
             signals=None, progress=True, coupling=None, force=False) -> SimulationResult:
    """Simulate an SSP once (see :class:`Simulation` for repeated runs)."""
    from ftlm_io.atomic import check_target, locked

    if output is None:
        lock = contextlib.nullcontext()
    else:   # refuse a bad target and take its lock before the FMUs are extracted
        inputs = [ssp_path] + ([parameter_set] if parameter_set is not None and Path(str(parameter_set)).is_file()
                               else [])
        check_target(output, inputs, "result CSV")
        lock = locked(output, "result CSV")
    with lock, Simulation(ssp_path, signals=signals) as sim:
        try:
            return sim.run(stop_time=stop_time, step_size=step_size, parameter_set=parameter_set,
                           overrides=overrides or {}, output=output, progress=progress, coupling=coupling,
                           force=force)
        except FtlmError as e:
            partial = sim.last_partial
            if partial is not None and str(partial) not in str(e):
                raise FtlmError(f"{e} (partial result kept in {partial})") from None
            raise
