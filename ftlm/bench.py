"""``ftlm bench``: what our master adds to what the FMUs cost, and every other route, on one machine.

Measured in one run, for each system whose SSP exists (the pythonfmu ``FTLM.ssp`` and
``FTLM_PSF.ssp``, the all-native ``FTLM_native.ssp`` and ``FTLM_PSF_native.ssp``; a system
whose SSP was not built gets a row saying so), each measurement in a fresh subprocess (so
that one tool's imports, threads or garbage do not slow down the next one), the median of
``--repeats`` processes:

* ``ftlm run``: :func:`ftlm_cosim.master.simulate` as the CLI calls it, writing the CSV
  (``ftlm_run``), writing Parquet (``ftlm_run_parquet``) and keeping the result in memory
  (``ftlm_run_memory``);
* the FMUs' own cost, **the limit of any master over these FMUs**: each component's FMU
  driven alone, with the parameters the SSP binds, from C (the replay entry of the master's
  compiled loop, ftlm_cosim/stepping.c) with the calls the master makes per step (fmi2SetReal
  of its connected inputs, fmi2GetReal of its outputs, fmi2DoStep), its inputs replayed from
  the recorded closed loop of the same run (so each FMU follows the closed-loop trajectory).
  Limit and master are measured the same way (C calling the FMUs). The step costs of the
  components add up to what the FMI calls alone take; ``ftlm run``'s stepping time over that
  sum is the master's own overhead (recording included); a second pass times every call from
  Python (median, p99), a breakdown;
* ``fmu_lockstep``: the same FMU calls from C, all FMUs interleaved step by step (no master);
* ``fmpy``: :func:`fmpy.ssp.simulation.simulate_ssp` on the SSP as built; ``libcosim``:
  libcosimpy's SSP loader (``CosimExecution.from_ssp_file``), fixed step, ``simulate_until``
  (for the fixed-time systems compared with ``ftlm run`` of the SSP as built, see below);
* ``floor`` (pythonfmu systems): :func:`ftlm_analysis.closed_loop.simulate`, the same
  packages in one process without FMI;
* the native fixed-time controller's whole sample through fmpy's own ctypes prototypes
  (fmi2SetReal of the 14 inputs, fmi2GetReal of tau1 and tau2, fmi2DoStep).

Wall times cover the whole call a user makes from Python with the modules imported
(opening the SSP and loading the FMUs included); "stepping" is what the tool lets us
separate (for ``ftlm run``: SimulationResult.wall_time, initialization, the loop and the
result file). The 1-minute load average is recorded before every measurement: the machine
may be shared. Targets are checked and listed; nothing here fails on a missed
target: speed is reported, not asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ftlm_io.atomic import write_text
from ftlm_io.errors import FtlmError
from ftlm_io.options import add_force_option
from ftlm_io.version import version

__all__ = ["run_bench", "add_arguments", "run", "main", "TARGETS", "SYSTEMS", "TOOLS"]

#: system -> (SSP file name, label, controller law of the floor)
SYSTEMS = {
    "fixed_time": ("FTLM.ssp", "fixed-time, pythonfmu", "fixed_time"),
    "psf": ("FTLM_PSF.ssp", "PSF, pythonfmu", "psf"),
    "fixed_time_native": ("FTLM_native.ssp", "fixed-time, native", "fixed_time"),
    "psf_native": ("FTLM_PSF_native.ssp", "PSF, native", "psf"),
}
TOOLS = ("ftlm_run", "ftlm_run_parquet", "ftlm_run_memory", "fmu_cost", "fmu_lockstep", "fmpy", "libcosim", "floor")
TOOL_LABEL = {
    "ftlm_run": "ftlm run, CSV",
    "ftlm_run_parquet": "ftlm run, Parquet",
    "ftlm_run_memory": "ftlm run, in memory",
    "fmu_cost": "sum of the FMUs' own step costs (the limit)",
    "fmu_lockstep": "the FMUs in lockstep, no master",
    "fmpy": "fmpy simulate_ssp",
    "libcosim": "libcosim (libcosimpy SSP loader)",
    "floor": "in process, no FMI (floor)",
}
FOREIGN_TOOLS = ("fmpy", "libcosim")
RUN_TOOLS = ("ftlm_run", "ftlm_run_parquet", "ftlm_run_memory")
OUTPUT_SUFFIX = {"ftlm_run": ".csv", "ftlm_run_parquet": ".parquet", "ftlm_run_memory": None}

#: the fixed-time controller's sample is timed in both discretisations (ftlm_controller.sampled): the
#: FMUs' default (implicit, one-sample computation delay) and the law as written at the sample
CONTROLLER_DISCRETISATIONS = {
    "controller_sample_fmpy": {"discretisation_1": 1, "discretisation_2": 1, "computation_delay": 1},
    "controller_sample_fmpy_explicit": {"discretisation_1": 0, "discretisation_2": 0, "computation_delay": 0},
}
CONTROLLER_DISCRETISATION_LABEL = {"controller_sample_fmpy": "implicit, delay 1",
                                   "controller_sample_fmpy_explicit": "explicit, no delay"}

TARGET_STOP_TIME, TARGET_STEP_SIZE = 20.0, 1e-3   # the span the targets are stated for
TARGETS = {
    "pythonfmu_run_over_fmu_cost": "<= 1.15 (FTLM.ssp, ftlm run with the CSV: stepping / sum of the FMUs' costs)",
    "native_run_wall_s": "<= 0.2 s (FTLM_native.ssp, ftlm run with the CSV, >= 100x real time: the whole call)",
    "native_run_stepping_s": "<= 0.2 s (the same run's stepping: initialization, loop, CSV; no opening, closing)",
    "native_libcosim_over_ftlm_run": "> 1 (FTLM_native.ssp: libcosim wall / ftlm run wall with the CSV, same span)",
    "native_fmpy_over_ftlm_run": "> 1 (FTLM_native.ssp: fmpy simulate_ssp wall / ftlm run wall with the CSV, "
                                 "same span)",
    "native_libcosim_over_ftlm_run_memory": "> 1 (the same, ftlm run in memory: libcosim records nothing)",
    "native_fmpy_over_ftlm_run_memory": "> 1 (the same, ftlm run in memory: fmpy records in memory too)",
    "native_controller_sample_median_us": "<= 10 us (FixedTimeControllerNative: setReal, getReal of the torque, "
                                          "doStep through fmpy)",
    "pythonfmu_realtime_factor": ">= 10 (FTLM.ssp, ftlm run with the CSV, 20 s in <= 2 s wall)",
    "pythonfmu_fmpy_over_ftlm_run": ">= 2 (FTLM.ssp, fmpy simulate_ssp / ftlm run, same span)",
}


# ----------------------------------------------------------------------------- workers
def _worker(spec: dict) -> dict:
    """One measurement, run in its own interpreter; returns a JSON-able dict."""
    case = spec["case"]
    if case in RUN_TOOLS:
        return _case_ftlm(spec)
    if case == "fmpy":
        return _case_fmpy(spec)
    if case == "libcosim":
        return _case_libcosim(spec)
    if case == "floor":
        return _case_floor(spec)
    if case == "fmu_cost":
        return _case_fmu_cost(spec)
    if case == "fmu_lockstep":
        return _case_fmu_lockstep(spec)
    raise ValueError(f"unknown case {case!r}")


# the modules simulate() imports on first use (lazily, inside functions), imported before the
# clock starts like the other tools' modules: the wall is the call, not the imports
_FTLM_RUN_MODULES = ("fmpy.fmi2", "fmpy.validation", "ssp.package", "ssp.writer", "ftlm_io.atomic",
                     "ftlm_cosim.master", "ftlm_cosim.fmu_log", "ftlm_cosim.result_rows", "concurrent.futures")
# (the CSV's formatter is compiled, in the stepping loop's library; Parquet is the parquet extra's)
_OUTPUT_MODULES = {".csv": (), ".parquet": ("pyarrow.parquet",), None: ()}


def _case_ftlm(spec):
    import importlib

    from ftlm_io.extras import require

    suffix = OUTPUT_SUFFIX[spec["case"]]
    t0 = time.perf_counter()
    for name in _FTLM_RUN_MODULES:
        importlib.import_module(name)
    for name in _OUTPUT_MODULES[suffix]:
        require(name, "parquet", f"ftlm bench's {spec['case']}")
    imports = time.perf_counter() - t0
    import numpy as np

    from ftlm_cosim.master import Simulation

    out = None if suffix is None else Path(spec["tmp"]) / f"{spec['case']}_{os.getpid()}{suffix}"
    # simulate() is Simulation + run + close; written out to take the CPU time of the run too
    # (process time: the CSV formatter thread included), robust where the machine is shared
    t0 = time.perf_counter()
    with Simulation(spec["ssp"]) as sim:
        t1 = time.perf_counter()
        c0 = time.process_time()
        r = sim.run(stop_time=spec["stop_time"], step_size=spec["step_size"], output=out, progress=False,
                    force=spec.get("force", False))
        cpu = time.process_time() - c0
        t2 = time.perf_counter()
    wall = time.perf_counter() - t0
    res = {"wall_s": wall, "run_s": r.wall_time, "run_cpu_s": cpu, "steps": r.steps, "rows": r.rows,
           "columns": len(r.columns), "open_s": t1 - t0, "close_s": wall - (t2 - t0), "imports_s": imports}
    if out is not None:
        res["file_bytes"] = out.stat().st_size
        out.unlink()
    if spec.get("record") and r.data is not None:
        # the closed loop's inputs, replayed to each FMU driven alone (fmu_cost)
        np.savez(spec["record"], data=r.data, columns=np.array(r.columns))
    return res


# fmpy and libcosim couple the FMUs with a one-step delay (each FMU steps on the inputs of
# the previous communication point), under which the paper's fixed-time law at 1 kHz diverges
# (after 2-5 s under fmpy, 12-15 s under libcosim). The fixed-time SSPs as built bind the
# robust set (robust-shaped), which survives that coupling over the full 20 s: so fmpy and libcosim
# run the SSP as built (libcosim applies its parameter binding; fmpy ignores SSD bindings and
# gets the bound values as its parameter set), over the full span, and are compared with
# `ftlm run` of that same SSP over the same span (ftlm_run_as_foreign); the other routes time
# the paper's law (run_bench).


def _law(system):
    return SYSTEMS[system][2]


def _bound_values(ssp) -> dict:
    """The values the SSD's parameter bindings give ("component.variable" -> value)."""
    from ssp.package import SSPPackage

    with SSPPackage(ssp) as pkg:
        return {f"{c}.{v}": p.value for (c, v), p in pkg.parameter_values.items()}


def _case_fmpy(spec):
    from types import SimpleNamespace

    from fmpy.ssp.simulation import simulate_ssp

    # fmpy ignores the SSD's parameter bindings: the bound values go in as its parameter set
    bound = _bound_values(spec["ssp"])
    pset = SimpleNamespace(parameters=[SimpleNamespace(name=k, value=v) for k, v in bound.items()]) if bound else None
    t0 = time.perf_counter()
    rows = simulate_ssp(spec["ssp"], stop_time=spec["stop_time"], step_size=spec["step_size"], parameter_set=pset)
    wall = time.perf_counter() - t0
    import numpy as np

    values = np.array(rows[-1].item() if len(rows) else (), dtype=float)
    reached = float(values[0]) if len(values) else 0.0
    if not np.isfinite(values).all():   # the loop diverged: no figure to compare
        raise RuntimeError(f"fmpy: non-finite values at t = {reached} s")
    return {"wall_s": wall, "rows": int(len(rows)), "reached_s": reached, "parameters_passed": len(bound)}


def _case_libcosim(spec):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    ns = 1_000_000_000
    t0 = time.perf_counter()
    ex = CosimExecution.from_ssp_file(str(spec["ssp"]), step_size=round(spec["step_size"] * ns))   # binding applied
    t1 = time.perf_counter()
    ok = ex.simulate_until(round(spec["stop_time"] * ns))
    t2 = time.perf_counter()
    reached = ex.status().current_time / ns
    # the execution's destruction (FMUs freed, its unpacked files removed) is part of the call,
    # as ftlm run's closing is
    del ex
    t3 = time.perf_counter()
    if not ok:
        raise RuntimeError(f"libcosim: simulate_until failed at t = {reached} s")
    return {"wall_s": t3 - t0, "run_s": t2 - t1, "load_s": t1 - t0, "close_s": t3 - t2, "reached_s": reached}


def _case_floor(spec):
    from ftlm_analysis.closed_loop import simulate
    from ftlm_controller import FixedTimeController, PSFController, ReferenceGenerator
    from ftlm_plant import Plant, PlantParameters

    law = FixedTimeController if _law(spec["system"]) == "fixed_time" else PSFController
    t0 = time.perf_counter()
    res = simulate(law(), Plant(PlantParameters()), ReferenceGenerator(), spec["stop_time"], spec["step_size"])
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "rows": int(len(res["time"]))}


def _set_parameters(fmu, variables, values, where):
    for name, value in values.items():
        var = variables[name]
        vr = [var.valueReference]
        if var.type == "Real":
            fmu.setReal(vr, [float(value)])
        elif var.type in ("Integer", "Enumeration"):
            fmu.setInteger(vr, [int(value)])
        elif var.type == "Boolean":
            fmu.setBoolean(vr, [bool(value)])
        elif var.type == "String":
            fmu.setString(vr, [str(value).encode()])
        else:
            raise RuntimeError(f"{where}: parameter {name} of type {var.type}")


class _DrivenFMU:
    """One component's FMU, instantiated alone with the parameters its SSP binds, and the
    arguments of its per-step calls: fmi2SetReal(connected inputs, replayed from the recorded
    run), fmi2GetReal(outputs), fmi2DoStep.

    ``calls`` "raw": the master's calling convention (ftlm_cosim.master.raw_fmi_function, ctypes
    objects as arguments); "fmpy": fmpy's own ctypes prototypes (FMU2Slave._functions).
    """

    def __init__(self, pkg, name, data, col, n, h, tmp, calls="raw", outputs=None, parameters=None):
        import ctypes

        import numpy as np
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave

        from ftlm_cosim.master import raw_fmi_function

        comp = pkg.components[name]
        md = self.md = comp.model_description
        self.variables = comp.variables
        driven = [c.end_connector for c in pkg.connections if c.end_element == name]
        ins = [self.variables[v] for v in driven if self.variables[v].type == "Real"]
        outs = [self.variables[k.name] for k in comp.connectors.values() if k.kind == "output" and k.type == "Real"]
        if outputs:
            outs = [self.variables[v] for v in outputs]
        self.params = {v: p.value for (c, v), p in pkg.parameter_values.items() if c == name}
        unknown = [v for v in (parameters or {}) if v not in self.variables]
        if unknown:
            raise RuntimeError(f"{name} ({md.modelName}) has no parameter {', '.join(unknown)}")
        self.params.update(parameters or {})   # e.g. the other discretisation of the controller
        unzip = extract(str(comp.fmu_path), unzipdir=str(Path(tmp) / f"fmu_{name}_{os.getpid()}"))
        missing = [f"{name}.{v.name}" for v in ins if f"{name}.{v.name}" not in col]
        if missing:
            raise RuntimeError(f"the recorded run has no column {', '.join(missing)}")
        self.name, self.n, self.stop = name, n, n * h
        self.U = np.ascontiguousarray(data[:n, [col[f"{name}.{v.name}"] for v in ins]]) if ins else np.zeros((n, 1))
        fmu = self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate(loggingOn=False)
        self.nin, self.nout = len(ins), len(outs)
        vr_in = (ctypes.c_uint * max(self.nin, 1))(*[v.valueReference for v in ins])
        vr_out = (ctypes.c_uint * max(self.nout, 1))(*[v.valueReference for v in outs])
        self.Y = np.zeros(max(self.nout, 1))
        dbl_p = ctypes.POINTER(ctypes.c_double)
        y_ptr = self.Y.ctypes.data_as(dbl_p)
        self.rows = [ctypes.cast(self.U.ctypes.data + 8 * self.U.shape[1] * k, dbl_p) for k in range(n)]
        self.calls = calls
        if calls == "raw":
            funcs = [raw_fmi_function(fmu.dll, f) for f in ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")]
            c = ctypes.c_void_p(fmu.component)
            n_in, n_out, self.one = ctypes.c_size_t(self.nin), ctypes.c_size_t(self.nout), ctypes.c_int(1)
            # the times are prepared outside the timed loops: the master builds two c_double per
            # step for all components together, a cost it carries itself
            self.times = [(ctypes.c_double(k * h), ctypes.c_double(h)) for k in range(n)]
        else:
            f = fmu._functions
            funcs = [f["fmi2SetReal"], f["fmi2GetReal"], f["fmi2DoStep"]]
            c, n_in, n_out, self.one = fmu.component, self.nin, self.nout, 1
            self.times = [(k * h, h) for k in range(n)]
        # everything a step needs, in the order the loops unpack it
        self.args = (funcs[0], funcs[1], funcs[2], c, vr_in, n_in, vr_out, n_out, y_ptr, self.nin)

    def c_component(self, y_off=0):
        """This FMU as the compiled loop's component (ftlm_cosim.stepping): its fmi2SetReal of the
        connected inputs, fmi2GetReal of the outputs (into Y[y_off ...]) and fmi2DoStep, by address."""
        import ctypes

        from ftlm_cosim.fmi_binding import raw_calls
        from ftlm_cosim.stepping import Component, address

        vr_in, vr_out = self.args[4], self.args[6]
        get_real, set_real, do_step = (address(f) for f in raw_calls(self.fmu, 2))   # what the master's loop calls
        return Component(fmi_version=2, instance=ctypes.c_void_p(self.fmu.component).value,
                         get_real=get_real, set_real=set_real, do_step=do_step, ny=self.nout,
                         vr_out=ctypes.addressof(vr_out), y_off=y_off, n1=self.nin, n2=0,
                         vr_in=ctypes.addressof(vr_in), identity=1)

    def initialize(self):
        fmu = self.fmu
        fmu.setupExperiment(startTime=0.0, stopTime=self.stop)
        _set_parameters(fmu, self.variables, self.params, self.name)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()

    def fail(self, k, s1, s2, s3):
        raise RuntimeError(f"{self.md.modelName}: FMI status {s1}/{s2}/{s3} at step {k}")

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _recorded(spec):
    import numpy as np

    rec = np.load(spec["record"])
    data, columns = rec["data"], [str(c) for c in rec["columns"]]
    return data, {c: i for i, c in enumerate(columns)}, min(int(spec["steps"]), len(data))


def _replay_in_c(driven, n, h):
    """The FMUs ``driven`` stepped in lockstep (one: alone) by the compiled loop's replay entry
    (ftlm_cosim/stepping.c, ftlm_replay): per step and FMU setReal(replayed inputs), getReal,
    doStep, called from C as the master calls them. (wall seconds, thread CPU seconds)."""
    import ctypes

    import numpy as np

    from ftlm_cosim.stepping import Component, library

    lib = library()
    offsets = np.cumsum([0] + [d.nout for d in driven])
    table = (Component * len(driven))(*[d.c_component(int(o)) for d, o in zip(driven, offsets)])
    inputs = (ctypes.c_void_p * len(driven))(*[d.U.ctypes.data for d in driven])
    Y = np.zeros(max(int(offsets[-1]), 1))
    which, step = ctypes.c_int64(), ctypes.c_int64()
    c0 = time.thread_time()
    t0 = time.perf_counter()
    status = lib.ftlm_replay(table, len(driven), inputs, n, h, Y.ctypes.data, ctypes.byref(which), ctypes.byref(step))
    total = time.perf_counter() - t0
    cpu = time.thread_time() - c0
    if status:
        d = driven[which.value]
        raise RuntimeError(f"{d.md.modelName}: FMI status {status} at step {step.value}")
    return total, cpu


def _case_fmu_cost(spec):
    """Drive one component's FMU alone, per step: setReal(connected inputs), getReal(outputs), doStep.

    Two passes on one instance (fmi2Reset between them): the first, the FMU's step cost (the
    limit), runs the steps from C the way the master's compiled loop does and times them with one
    clock (total / steps); the second calls every function from Python through ctypes (the
    master's old calling convention, ``calls``) and times each call (median, p99: a breakdown of
    where the time goes, ctypes' own ~0.3 us per call included).
    """
    import numpy as np

    from ssp.package import SSPPackage

    data, col, n = _recorded(spec)
    with SSPPackage(spec["ssp"]) as pkg:
        d = _DrivenFMU(pkg, spec["component"], data, col, n, float(spec["step_size"]), spec["tmp"],
                       spec.get("calls", "raw"), spec.get("outputs"), spec.get("parameters"))
    set_real, get_real, do_step, c, vr_in, n_in, vr_out, n_out, y_ptr, nin = d.args
    rows, times, one = d.rows, d.times, d.one
    # pass 1: the whole loop from C, one clock
    d.initialize()
    total, cpu = _replay_in_c([d], n, float(spec["step_size"]))
    # pass 2: every call from Python, timed
    d.fmu.reset()
    d.initialize()
    clock = time.perf_counter_ns
    t_set = np.zeros(n, dtype=np.int64)
    t_get = np.zeros(n, dtype=np.int64)
    t_step = np.zeros(n, dtype=np.int64)
    for k in range(n):
        a = clock()
        s1 = set_real(c, vr_in, n_in, rows[k]) if nin else 0
        b = clock()
        s2 = get_real(c, vr_out, n_out, y_ptr)
        e = clock()
        t, dt = times[k]
        s3 = do_step(c, t, dt, one)
        f = clock()
        t_set[k], t_get[k], t_step[k] = b - a, e - b, f - e
        if s1 > 1 or s2 > 1 or s3 > 1:
            d.fail(k, s1, s2, s3)
    d.close()

    def stats(ns):
        us = ns / 1000.0
        return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
                "mean_us": float(us.mean())}

    out = {"model": d.md.modelName, "steps": n, "total_s": total, "cpu_s": cpu, "step_mean_us": total / n * 1e6,
           "loop": "c",
           "doStep": stats(t_step), "getReal": stats(t_get), "sample": stats(t_set + t_get + t_step),
           "inputs": d.nin, "outputs": d.nout, "calls": d.calls}
    if d.nin:
        out["setReal"] = stats(t_set)
    return out


def _case_fmu_lockstep(spec):
    """Every component's FMU in one process, stepped in lockstep with replayed inputs, no master:
    the same calls as the FMUs driven alone (from C, as the limit), interleaved as any
    single-process master must. Interleaving costs by itself (the FMUs evict each other's code
    and data from the caches)."""
    from ssp.package import SSPPackage

    data, col, n = _recorded(spec)
    with SSPPackage(spec["ssp"]) as pkg:
        driven = [_DrivenFMU(pkg, name, data, col, n, float(spec["step_size"]), spec["tmp"])
                  for name in pkg.components]
    for d in driven:
        d.initialize()
    total, cpu = _replay_in_c(driven, n, float(spec["step_size"]))
    for d in driven:
        d.close()
    return {"wall_s": total, "run_s": total, "run_cpu_s": cpu, "steps": n, "components": [d.name for d in driven]}


def _spawn(spec: dict, timeout: float) -> dict:
    """Run one case in a fresh interpreter; returns its dict or {'error': text}."""
    cmd = [sys.executable, "-m", "ftlm.bench", "--worker", json.dumps(spec)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=dict(os.environ))
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:g} s"}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("BENCH-RESULT ")]
    if p.returncode != 0 or not lines:
        tail = " | ".join((p.stderr or p.stdout).strip().splitlines()[-3:])
        return {"error": f"exit code {p.returncode}: {tail}"}
    return json.loads(lines[-1][len("BENCH-RESULT "):])


def _load() -> float | None:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else None


# ----------------------------------------------------------------------------- machine
def machine_info() -> dict:
    import numpy

    info = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": numpy.__version__,
        "load_average_1_5_15": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "env": {k: os.environ[k] for k in sorted(os.environ)
                if k.startswith(("OPENBLAS", "OMP_", "MKL_", "PYTHONHASHSEED"))},
    }
    for mod in ("fmpy", "pythonfmu", "libcosimpy", "scipy", "pyarrow"):
        try:
            from importlib.metadata import version as dist_version
            info[mod] = dist_version(mod)
        except Exception:
            info[mod] = None
    try:
        cfg = numpy.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {})
        info["numpy_blas"] = f"{blas.get('name', '?')} {blas.get('version', '')}".strip()
    except Exception:
        info["numpy_blas"] = None
    return info


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


# ----------------------------------------------------------------------------- driver
def run_bench(out_dir="results/bench", repeats=3, quick=False, stop_time=None, step_size=1e-3,
              ssp_dir=None, tools=TOOLS, systems=tuple(SYSTEMS), ssp_paths=None, log=None,
              timeout=900.0, force=False) -> dict:
    """Run the suite; writes ``bench.json`` and ``bench.md`` into ``out_dir``; returns the result dict.

    ``ssp_paths``: {system: path} taking the place of ``<ssp_dir>/<file>`` (e.g. a native
    system assembled with ``ftlm run --replace``). The numbers and the targets are checked
    before anything runs; when every measurement fails, the previous bench.json and bench.md
    are kept and the failure is one FtlmError."""
    from ftlm_io.atomic import check_folder, check_target, locked
    from ftlm_io.options import check_numbers

    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    out_dir = Path(out_dir)
    if stop_time is None:
        stop_time = 1.0 if quick else 20.0
    check_numbers(start_time=0.0, stop_time=stop_time, step_size=step_size, repeats=repeats, timeout=timeout,
                  force=force)
    if quick:
        repeats = min(repeats, 1)
    inputs = [p for p in (ssp_dir, *(ssp_paths or {}).values()) if p is not None]
    check_folder(out_dir, inputs, "bench results")
    for name in ("bench.json", "bench.md"):
        check_target(out_dir / name, inputs, "bench results")
    with locked(out_dir, "bench results", folder=True):
        return _run_bench(out_dir, repeats, quick, stop_time, step_size, ssp_dir, tools, systems, ssp_paths, log,
                          timeout, force)


def _run_bench(out_dir, repeats, quick, stop_time, step_size, ssp_dir, tools, systems, ssp_paths, log, timeout,
               force) -> dict:
    started = time.time()
    result: dict = {
        "ftlm_version": version(),
        "machine": machine_info(),
        "settings": {"stop_time": stop_time, "step_size": step_size, "repeats": repeats, "quick": bool(quick),
                     "tools": list(tools), "systems": list(systems)},
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        "systems": {},
    }
    with tempfile.TemporaryDirectory(prefix="ftlm-bench-") as tmp:
        tmp = Path(tmp)
        if ssp_dir is None:
            from .build import build_all

            build = out_dir / "build"
            log(f"ftlm bench: building the FMUs and SSPs into {build}")
            build_all(build)
            ssp_dir = build
        ssp_dir = Path(ssp_dir)
        result["settings"]["ssp_dir"] = str(ssp_dir)
        for system in systems:
            ssp = built = Path((ssp_paths or {}).get(system) or ssp_dir / SYSTEMS[system][0])
            if SYSTEMS[system][2] == "fixed_time":
                # every route times the paper's law, the FMUs' defaults (fmpy ignores the binding
                # and the floor uses the defaults): the routes that read the binding run the
                # paper-simulation variant (the default binding is the FMUs' start values too,
                # but only as long as those are the paper's)
                from ssp.variants import variant_names, with_default_variant

                if ssp.is_file() and "paper-simulation" in variant_names(ssp):
                    ssp = with_default_variant(ssp, "paper-simulation", tmp / f"{system}_{ssp.name}")
            sysres: dict = {"ssp": str(ssp), "foreign_ssp": str(built), "label": SYSTEMS[system][1], "tools": {}}
            result["systems"][system] = sysres
            if not ssp.is_file():
                sysres["not_built"] = f"{ssp} not built"
                log(f"ftlm bench: {SYSTEMS[system][1]}: {ssp} not built, skipped")
                continue
            _bench_system(system, ssp, built, sysres, tools, stop_time, step_size, repeats, tmp, timeout, log,
                          force)
    measured = [m for s in result["systems"].values() for m in s.get("tools", {}).values()]
    failed = [m for m in measured if m.get("error")]
    if measured and len(failed) == len(measured):   # nothing measured: the last good bench stays
        raise FtlmError(f"ftlm bench: every measurement failed ({len(failed)}; the first: {failed[0]['error']}); "
                        f"{out_dir / 'bench.json'} and bench.md are unchanged")
    result["targets"] = _targets(result)
    result["elapsed_s"] = time.time() - started
    write_text(out_dir / "bench.json", json.dumps(result, indent=2) + "\n")
    write_text(out_dir / "bench.md", markdown(result))
    return result


def _bench_system(system, ssp, foreign_ssp, sysres, tools, stop_time, step_size, repeats, tmp, timeout, log,
                  force=False):
    """``ssp``: what our routes time (the fixed-time systems: the paper's law); ``foreign_ssp``:
    the SSP as built, which fmpy and libcosim run (and ftlm run again, to compare, if it differs)."""
    native = system.endswith("_native")
    record = tmp / f"record_{system}.npz"
    run_tools = [t for t in tools if t in RUN_TOOLS or t in FOREIGN_TOOLS or t == "fmu_lockstep"
                 or (t == "floor" and not native)]
    if ("fmu_cost" in tools or "fmu_lockstep" in tools) and "ftlm_run_memory" not in run_tools:
        run_tools.insert(0, "ftlm_run_memory")   # the recorded inputs of the FMU costs
    steps = round(stop_time / step_size)
    for tool in run_tools:
        first = {"record": str(record)} if tool == "ftlm_run_memory" else {}
        every = {"record": str(record), "steps": steps} if tool == "fmu_lockstep" else {}
        if every and not record.is_file():
            sysres["tools"][tool] = {"stop_time": stop_time, "error": "no recorded run (ftlm run in memory failed)",
                                     "wall_s": [], "median_wall_s": None, "load_1min": []}
            continue
        route_ssp = foreign_ssp if tool in FOREIGN_TOOLS else ssp
        sysres["tools"][tool] = _measure(tool, system, route_ssp, stop_time, step_size, repeats, tmp, timeout, log,
                                         first, every, force)
    if Path(foreign_ssp) != Path(ssp) and any(t in tools for t in FOREIGN_TOOLS):
        # the foreign tools' SSP through our master, for the comparison: with the CSV, and in
        # memory (libcosim records nothing, fmpy records in memory)
        sysres["ftlm_run_as_foreign"] = _measure("ftlm_run", system, foreign_ssp, stop_time, step_size, repeats,
                                                 tmp, timeout, log)
        sysres["ftlm_run_memory_as_foreign"] = _measure("ftlm_run_memory", system, foreign_ssp, stop_time,
                                                        step_size, repeats, tmp, timeout, log)
    if "fmu_cost" in tools:
        sysres["fmu_cost"] = _fmu_costs(system, ssp, record, stop_time, step_size, repeats, tmp, timeout, log)
        if _law(system) == "fixed_time" and "controller" in sysres["fmu_cost"]["components"]:
            # the controller's whole sample as a host calling through fmpy sees it (torque only),
            # in both discretisations (the inputs replayed are the recorded loop's either way)
            for key, parameters in CONTROLLER_DISCRETISATIONS.items():
                sysres[key] = _fmu_cost_component(
                    system, ssp, "controller", record, stop_time, step_size, repeats, tmp, timeout, log,
                    calls="fmpy", outputs=["tau1", "tau2"], parameters=parameters)
    _ratios(sysres)


def _measure(tool, system, ssp, stop_time, step_size, repeats, tmp, timeout, log, first=None, every=None,
             force=False) -> dict:
    """Median over ``repeats`` fresh processes of one route on one system."""
    walls, runs, cpus, loads, errors, last, reps = [], [], [], [], [], {}, []
    for rep in range(repeats):
        spec = {"case": tool, "system": system, "ssp": str(ssp), "stop_time": stop_time,
                "step_size": step_size, "tmp": str(tmp), "force": force}
        spec.update(every or {})
        if rep == 0:
            spec.update(first or {})
        log(f"ftlm bench: {SYSTEMS[system][1]:22s} {TOOL_LABEL[tool]:34s} {stop_time:g} s, run {rep + 1}/{repeats} ...")
        loads.append(_load())
        r = _spawn(spec, timeout)
        if "error" in r:
            errors.append(r["error"])
            log(f"ftlm bench:   failed: {r['error']}")
            break
        last = r
        reps.append(r)
        walls.append(r["wall_s"])
        if "run_s" in r:
            runs.append(r["run_s"])
        if "run_cpu_s" in r:
            cpus.append(r["run_cpu_s"])
        log(f"ftlm bench:   {r['wall_s']:.3f} s wall" + (f", {r['run_s']:.3f} s stepping" if "run_s" in r else ""))
    entry = {"stop_time": stop_time, "wall_s": walls, "median_wall_s": statistics.median(walls) if walls else None,
             "load_1min": loads}
    for key in ("columns", "file_bytes"):
        if key in last:
            entry[key] = last[key]
    for key in ("open_s", "close_s", "imports_s"):   # opening (SSP, FMUs), closing, imports before the clock
        if key in last:
            entry[f"median_{key}"] = statistics.median(r[key] for r in reps)
    if runs:
        entry["run_s"] = runs
        entry["median_run_s"] = statistics.median(runs)
    if cpus:
        entry["run_cpu_s"] = cpus
        entry["median_run_cpu_s"] = statistics.median(cpus)
    if errors:
        entry["error"] = errors[0]
    if entry["median_wall_s"]:
        entry["realtime_factor"] = stop_time / entry["median_wall_s"]
    return entry


def _fmu_cost_component(system, ssp, component, record, stop_time, step_size, repeats, tmp, timeout, log,
                        calls="raw", outputs=None, parameters=None) -> dict:
    steps = round(stop_time / step_size)
    reps, loads = [], []
    for rep in range(repeats):
        log(f"ftlm bench: {SYSTEMS[system][1]:22s} FMU cost of {component} ({calls} calls"
            + (f", outputs {', '.join(outputs)}" if outputs else "")
            + "".join(f", {k} = {v}" for k, v in (parameters or {}).items()) + f"), run {rep + 1}/{repeats} ...")
        loads.append(_load())
        r = _spawn({"case": "fmu_cost", "ssp": str(ssp), "component": component, "record": str(record),
                    "steps": steps, "step_size": step_size, "tmp": str(tmp), "calls": calls,
                    "outputs": outputs, "parameters": parameters}, timeout)
        if "error" in r:
            log(f"ftlm bench:   failed: {r['error']}")
            return {"error": r["error"], "load_1min": loads}
        reps.append(r)
        log(f"ftlm bench:   step {r['step_mean_us']:.2f} us mean, sample median {r['sample']['median_us']:.2f} us")
    out = {k: reps[0][k] for k in ("model", "steps", "inputs", "outputs", "calls")}
    if parameters:
        out["parameters"] = dict(parameters)
    out["repeats"] = len(reps)
    out["load_1min"] = loads
    out["total_s"] = [r["total_s"] for r in reps]
    out["median_total_s"] = statistics.median(out["total_s"])
    out["step_mean_us"] = out["median_total_s"] / out["steps"] * 1e6
    out["cpu_s"] = [r["cpu_s"] for r in reps]
    out["median_cpu_s"] = statistics.median(out["cpu_s"])
    for call in ("setReal", "getReal", "doStep", "sample"):
        if call in reps[0]:
            out[call] = {k: statistics.median(r[call][k] for r in reps) for k in reps[0][call]}
    return out


def _fmu_costs(system, ssp, record, stop_time, step_size, repeats, tmp, timeout, log) -> dict:
    if not record.is_file():
        return {"error": "no recorded run (ftlm run in memory failed)", "components": {}}
    from ssp.package import SSPPackage

    with SSPPackage(ssp) as pkg:
        names = list(pkg.components)
    comps = {n: _fmu_cost_component(system, ssp, n, record, stop_time, step_size, repeats, tmp, timeout, log)
             for n in names}
    out: dict = {"components": comps}
    failed = [n for n, c in comps.items() if "error" in c]
    if failed:
        out["error"] = f"component {', '.join(failed)}: {comps[failed[0]]['error']}"
    else:
        out["sum_s"] = sum(c["median_total_s"] for c in comps.values())
        out["sum_cpu_s"] = sum(c["median_cpu_s"] for c in comps.values())
        out["sum_step_us"] = sum(c["step_mean_us"] for c in comps.values())
        out["steps"] = next(iter(comps.values()))["steps"]
    return out


def _ratios(sysres):
    """Per route: stepping (else wall) over the FMUs' sum; foreign tools over ftlm run (same span)."""
    r = {}
    limit = (sysres.get("fmu_cost") or {}).get("sum_s")
    limit_cpu = (sysres.get("fmu_cost") or {}).get("sum_cpu_s")
    lockstep = sysres["tools"].get("fmu_lockstep", {})
    for tool, e in sysres["tools"].items():
        if tool not in RUN_TOOLS and tool != "fmu_lockstep":
            continue
        if limit and e.get("median_run_s"):
            r[f"{tool}_over_fmu_cost"] = e["median_run_s"] / limit
        if limit_cpu and e.get("median_run_cpu_s"):
            r[f"{tool}_over_fmu_cost_cpu"] = e["median_run_cpu_s"] / limit_cpu
        if lockstep.get("median_run_s") and e.get("median_run_s"):
            r[f"{tool}_over_lockstep"] = e["median_run_s"] / lockstep["median_run_s"]
    base = sysres["tools"].get("ftlm_run", {}).get("median_wall_s")
    base_memory = sysres["tools"].get("ftlm_run_memory", {}).get("median_wall_s")
    short = (sysres.get("ftlm_run_as_foreign") or {}).get("median_wall_s")
    short_memory = (sysres.get("ftlm_run_memory_as_foreign") or {}).get("median_wall_s")
    floor = sysres["tools"].get("floor", {}).get("median_wall_s")
    for tool in FOREIGN_TOOLS:
        v = sysres["tools"].get(tool, {}).get("median_wall_s")
        ref = short or base
        ref_memory = short_memory or base_memory
        if v and ref:
            r[f"{tool}_over_ftlm_run"] = v / ref
        if v and ref_memory:
            r[f"{tool}_over_ftlm_run_memory"] = v / ref_memory
    if floor and base:
        r["ftlm_run_over_floor"] = base / floor
    sysres["ratios"] = r


def _targets(res) -> list[dict]:
    systems = res["systems"]
    py = systems.get("fixed_time", {})
    nat = systems.get("fixed_time_native", {})

    settings = res["settings"]
    # the targets are stated for 20 s at 1 ms; another run is reported, not judged
    other_span = None
    if settings["stop_time"] != TARGET_STOP_TIME or settings["step_size"] != TARGET_STEP_SIZE:
        other_span = (f"not judged: the target is for {TARGET_STOP_TIME:g} s at {TARGET_STEP_SIZE * 1e3:g} ms "
                      f"(this run: {settings['stop_time']:g} s at {settings['step_size'] * 1e3:g} ms)")

    def check(name, entry, value, ok, loads=None, why=None, any_span=False):
        if entry.get("not_built"):
            why, value = entry["not_built"], None
        elif why is not None:
            value = None
        elif value is None:
            why = "not measured"
        judged = value is not None and (any_span or other_span is None)
        if value is not None and not judged:
            why = other_span
        return {"name": name, "limit": TARGETS[name], "value": value,
                "ok": bool(ok(value)) if judged else None, "note": why, "load_1min": loads}

    def loads(entry, *tools):
        out = []
        for t in tools:
            own = t.startswith(("fmu_cost", "controller_sample", "ftlm_run_as", "ftlm_run_memory_as"))
            e = entry.get(t) if own else entry.get("tools", {}).get(t)
            if not e:
                continue
            if t == "fmu_cost":
                for c in e.get("components", {}).values():
                    out += [x for x in c.get("load_1min", []) if x is not None]
            else:
                out += [x for x in e.get("load_1min", []) if x is not None]
        return [min(out), max(out)] if out else None

    py_run = py.get("tools", {}).get("ftlm_run", {})
    nat_run = nat.get("tools", {}).get("ftlm_run", {})
    ctrl = nat.get("controller_sample_fmpy") or {}
    ctrl_why = None
    if ctrl.get("model") and ctrl["model"] != "FixedTimeControllerNative":
        ctrl_why = f"the controller of {Path(nat.get('ssp', '?')).name} is {ctrl['model']}"
    return [
        check("pythonfmu_run_over_fmu_cost", py, py.get("ratios", {}).get("ftlm_run_over_fmu_cost"),
              lambda v: v <= 1.15, loads(py, "ftlm_run", "fmu_cost")),
        check("native_run_wall_s", nat, nat_run.get("median_wall_s"), lambda v: v <= 0.2, loads(nat, "ftlm_run")),
        check("native_run_stepping_s", nat, nat_run.get("median_run_s"), lambda v: v <= 0.2, loads(nat, "ftlm_run")),
        check("native_libcosim_over_ftlm_run", nat, nat.get("ratios", {}).get("libcosim_over_ftlm_run"),
              lambda v: v > 1, loads(nat, "libcosim", "ftlm_run_as_foreign")),
        check("native_fmpy_over_ftlm_run", nat, nat.get("ratios", {}).get("fmpy_over_ftlm_run"),
              lambda v: v > 1, loads(nat, "fmpy", "ftlm_run_as_foreign")),
        check("native_libcosim_over_ftlm_run_memory", nat,
              nat.get("ratios", {}).get("libcosim_over_ftlm_run_memory"), lambda v: v > 1,
              loads(nat, "libcosim", "ftlm_run_memory_as_foreign")),
        check("native_fmpy_over_ftlm_run_memory", nat, nat.get("ratios", {}).get("fmpy_over_ftlm_run_memory"),
              lambda v: v > 1, loads(nat, "fmpy", "ftlm_run_memory_as_foreign")),
        check("native_controller_sample_median_us", nat, (ctrl.get("sample") or {}).get("median_us"),
              lambda v: v <= 10, loads(nat, "controller_sample_fmpy"), ctrl_why, any_span=True),
        check("pythonfmu_realtime_factor", py, py_run.get("realtime_factor"), lambda v: v >= 10,
              loads(py, "ftlm_run")),
        check("pythonfmu_fmpy_over_ftlm_run", py, py.get("ratios", {}).get("fmpy_over_ftlm_run"),
              lambda v: v >= 2, loads(py, "fmpy", "ftlm_run_as_foreign")),
    ]


# ----------------------------------------------------------------------------- report
def _fmt(v, spec=".3f"):
    return "-" if v is None else format(v, spec)


def _load_range(loads):
    loads = [x for x in (loads or []) if x is not None]
    if not loads:
        return "-"
    lo, hi = min(loads), max(loads)
    return f"{lo:.1f}" if abs(hi - lo) < 0.05 else f"{lo:.1f}-{hi:.1f}"


def markdown(res) -> str:
    s = res["settings"]
    m = res["machine"]
    lines = [
        f"# ftlm bench ({res['started']}, ftlm {res.get('ftlm_version', 'unknown')})",
        "",
        f"Closed loop {s['stop_time']:g} s at h = {s['step_size'] * 1e3:g} ms, median of {s['repeats']} run(s), "
        "each in a fresh process. Wall = the whole call from Python (SSP opened, FMUs loaded); stepping = "
        "initialization, the loop and the result file. Limit = the FMUs' own step costs added up (each FMU "
        "driven alone from C with the master's calls, inputs replayed from the recorded closed loop). CPU = process "
        "time of the stepping (the CSV formatter thread included) and thread time of the FMUs driven alone: "
        "on a shared machine the CPU ratio is the steadier one. Lockstep = the same FMU calls with the same "
        "replayed inputs, the FMUs interleaved step by step in one process and no master: what interleaving "
        "costs by itself (caches), so stepping / lockstep is the master's own share. "
        "Load = the 1-minute load average before each run (2 cores: above ~1 the machine was shared).",
        "",
        "| system | route | span [s] | wall [s] | stepping [s] | x real time | stepping / limit | "
        "stepping / lockstep | CPU [s] | CPU / limit's CPU | load |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for system, sr in res["systems"].items():
        label = sr.get("label", system)
        if sr.get("not_built"):
            lines.append(f"| {label} | not built: {sr['not_built']} | | | | | | | | | |")
            continue
        ratios = sr.get("ratios", {})
        for tool, e in sr["tools"].items():
            if e.get("error"):
                lines.append(f"| {label} | {TOOL_LABEL[tool]} | {e['stop_time']:g} | failed: {e['error']} | | | | | | | |")
                continue
            lines.append(f"| {label} | {TOOL_LABEL[tool]} | {e['stop_time']:g} | {_fmt(e.get('median_wall_s'))} | "
                         f"{_fmt(e.get('median_run_s'))} | {_fmt(e.get('realtime_factor'), '.1f')} | "
                         f"{_fmt(ratios.get(f'{tool}_over_fmu_cost'), '.2f')} | "
                         f"{_fmt(ratios.get(f'{tool}_over_lockstep'), '.2f')} | {_fmt(e.get('median_run_cpu_s'))} | "
                         f"{_fmt(ratios.get(f'{tool}_over_fmu_cost_cpu'), '.2f')} | {_load_range(e.get('load_1min'))} |")
        for key, tool in (("ftlm_run_as_foreign", "ftlm_run"),
                          ("ftlm_run_memory_as_foreign", "ftlm_run_memory")):
            short = sr.get(key)
            if not short:
                continue
            if short.get("error"):
                lines.append(f"| {label} | {TOOL_LABEL[tool]} (the SSP as built, as fmpy and libcosim run it) | {short['stop_time']:g} | "
                             f"failed: {short['error']} | | | | | | | |")
                continue
            lines.append(f"| {label} | {TOOL_LABEL[tool]} (the SSP as built, as fmpy and libcosim run it) | {short['stop_time']:g} | "
                         f"{_fmt(short.get('median_wall_s'))} | {_fmt(short.get('median_run_s'))} | "
                         f"{_fmt(short.get('realtime_factor'), '.1f')} | - | - | {_fmt(short.get('median_run_cpu_s'))} | - | "
                         f"{_load_range(short.get('load_1min'))} |")
        fc = sr.get("fmu_cost")
        if fc:
            if fc.get("error"):
                lines.append(f"| {label} | {TOOL_LABEL['fmu_cost']} | | failed: {fc['error']} | | | | | | | |")
            else:
                ld = [x for c in fc["components"].values() for x in c.get("load_1min", [])]
                lines.append(f"| {label} | {TOOL_LABEL['fmu_cost']} | {fc['steps'] * s['step_size']:g} | - | "
                             f"{_fmt(fc['sum_s'])} | - | 1.00 | - | {_fmt(fc.get('sum_cpu_s'))} | 1.00 | "
                             f"{_load_range(ld)} |")
    parts = [f"{sr.get('label', sy)}, {TOOL_LABEL[t]}: {e['median_open_s']:.3f} + {e['median_close_s']:.3f} s"
             for sy, sr in res["systems"].items() for t, e in sr.get("tools", {}).items()
             if t in RUN_TOOLS and e.get("median_open_s") is not None]
    if parts:
        lines += ["", "ftlm run's wall beyond the stepping, opening (SSP read and checked, FMUs extracted and "
                  "instantiated) + closing (FMUs freed, the extraction folder removed): " + "; ".join(parts) + "."]
    lines += ["", "fmpy and libcosim couple the FMUs with a one-step delay, under which the paper's fixed-time "
              "law diverges; on the fixed-time systems they run the SSP as built (its default binding, the FMUs' start "
              "values: where those are the paper's law, a long span stops at its barrier; fmpy gets the bound values "
              "as its parameter set) over the full span, "
              "and are compared with ftlm run of that same SSP (the rows marked 'the SSP as built'); the other "
              "routes time the paper's law (paper-simulation).", ""]
    lines += ["Per FMU, driven alone (inputs replayed from the closed loop), per step setReal -> getReal -> doStep. "
              "Step = the whole loop run from C as the master's compiled loop runs it, over the steps (the limit); "
              "the per-call medians / p99 are a second pass calling each function from Python through ctypes "
              "(calls: raw = argument-free ctypes functions, fmpy = fmpy's prototypes), ctypes' cost included:", "",
              "| system | component | FMU | calls | step [us] | setReal [us] med / p99 | getReal [us] | doStep [us] | "
              "sample [us] med / p99 | load |",
              "|---|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for system, sr in res["systems"].items():
        entries = list((sr.get("fmu_cost") or {}).get("components", {}).items())
        for key, label in CONTROLLER_DISCRETISATION_LABEL.items():
            if sr.get(key):
                entries.append((f"controller (tau only; {label})", sr[key]))
        for comp, e in entries:
            if "error" in e:
                lines.append(f"| {sr.get('label', system)} | {comp} | failed: {e['error']} | | | | | | | |")
                continue

            def mp(call, e=e):
                c = e.get(call)
                return "-" if not c else f"{c['median_us']:.2f} / {c['p99_us']:.1f}"
            lines.append(f"| {sr.get('label', system)} | {comp} | {e['model']} | {e['calls']} | "
                         f"{e['step_mean_us']:.2f} | {mp('setReal')} | {mp('getReal')} | {mp('doStep')} | "
                         f"{mp('sample')} | {_load_range(e.get('load_1min'))} |")
    lines += ["", "Targets (the last two: the pythonfmu FTLM.ssp's speed):", "",
              "| target | limit | measured | holds | load |", "|---|---|---:|---|---:|"]
    for t in res["targets"]:
        ok = {True: "yes", False: "**no**", None: t.get("note") or "not measured"}[t["ok"]]
        lines.append(f"| {t['name']} | {t['limit']} | {_fmt(t['value'], '.3f')} | {ok} | "
                     f"{_load_range(t.get('load_1min'))} |")
    env = ", ".join(f"{k}={v}" for k, v in m["env"].items()) or "none set"
    lines += ["", f"Machine: {m['cpu_model']}, {m['cpu_count']} cores, {m['platform']}; Python {m['python']}, "
              f"numpy {m['numpy']} ({m.get('numpy_blas')}), fmpy {m.get('fmpy')}, pythonfmu {m.get('pythonfmu')}, "
              f"libcosimpy {m.get('libcosimpy')}, pyarrow {m.get('pyarrow')}; BLAS/OpenMP environment: {env}; "
              f"load average at start {m.get('load_average_1_5_15')}.", ""]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- CLI
def _ssp_override(text):
    name, sep, path = text.partition("=")
    if not sep or name not in SYSTEMS or not path:
        raise argparse.ArgumentTypeError(f"{text!r}: expected SYSTEM=PATH.ssp with SYSTEM one of {', '.join(SYSTEMS)}")
    return name, Path(path)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--output-dir", type=Path, default=Path("results/bench"),
                   help="where bench.json and bench.md go (default results/bench)")
    p.add_argument("--repeats", type=int, default=3, help="runs per measurement (median reported)")
    add_force_option(p)
    p.add_argument("--quick", action="store_true", help="short check: 1 s simulated, 1 run")
    p.add_argument("--stop-time", type=float, help="simulated time [s] (default 20, --quick 1)")
    p.add_argument("--step-size", type=float, default=1e-3)
    p.add_argument("--ssp-dir", type=Path,
                   help="use the SSPs (FTLM.ssp, FTLM_PSF.ssp, FTLM_native.ssp, FTLM_PSF_native.ssp) from here "
                        "instead of building the working tree")
    p.add_argument("--ssp", type=_ssp_override, action="append", default=[], metavar="SYSTEM=PATH",
                   help=f"measure this SSP as SYSTEM ({', '.join(SYSTEMS)}), e.g. a system assembled with "
                        "--replace; repeatable")
    p.add_argument("--systems", nargs="+", choices=list(SYSTEMS), default=list(SYSTEMS))
    p.add_argument("--tools", nargs="+", choices=TOOLS, default=list(TOOLS))


def run(args) -> int:
    res = run_bench(out_dir=args.output_dir, repeats=args.repeats, quick=args.quick, stop_time=args.stop_time,
                    step_size=args.step_size, ssp_dir=args.ssp_dir, tools=tuple(args.tools),
                    systems=tuple(args.systems), ssp_paths=dict(args.ssp), force=args.force)
    print(markdown(res))
    print(f"written: {Path(args.output_dir) / 'bench.json'}, {Path(args.output_dir) / 'bench.md'}")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        res = _worker(json.loads(argv[1]))
        sys.stdout.write("\nBENCH-RESULT " + json.dumps(res) + "\n")
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)   # skip interpreter teardown: FMU libraries may not unload cleanly
    p = argparse.ArgumentParser(prog="ftlm bench", description=__doc__.splitlines()[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
