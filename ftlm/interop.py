"""Running our SSPs in other importers: libcosim (libcosimpy) and fmpy's SSP simulator.

See docs/interop.md. Both helpers return ``(time, {"component.variable": values})``
with one sample per communication point after t0 (libcosim) or including t0 (fmpy).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ftlm_io.errors import FtlmError

__all__ = ["RIGID_ARM_MAP", "NATIVE_PLANT_MAP", "run_libcosim", "run_fmpy_ssp", "to_nanoseconds", "select_set",
           "values_only_reals_lose"]

#: ``--map`` for putting native/RigidArm2 in the plant's place: ours (FTLMPlant names) -> theirs.
#: The rigid arm has no link deflection: alpha*/dalpha* are left unconnected (the controller
#: keeps its start value 0 for them).
RIGID_ARM_MAP = {
    "theta1": "q1", "theta2": "q2", "dtheta1": "qd1", "dtheta2": "qd2",
    "alpha1": "", "alpha2": "", "dalpha1": "", "dalpha2": "",
    "tau1": "torque1", "tau2": "torque2",
    "b_r1": "deadband_hi1", "b_l1": "deadband_lo1", "b_r2": "deadband_hi2", "b_l2": "deadband_lo2",
}
#: the native plant uses our names: no mapping
NATIVE_PLANT_MAP: dict[str, str] = {}


def to_nanoseconds(step_size: float) -> int:
    """libcosim's time unit: an integer number of nanoseconds (exact for our 1 ms)."""
    ns = round(step_size * 1e9)
    if ns <= 0 or abs(ns - step_size * 1e9) > 1e-6 * max(1.0, step_size * 1e9):
        raise FtlmError(f"step size {step_size!r} s is not a whole number of nanoseconds (libcosim)")
    return int(ns)


def run_libcosim(ssp_path, stop_time: float, step_size: float | None = None, signals=None,
                 initial_values: dict[str, float] | None = None, parameter_set: str | None = None,
                 allow_failure: bool = False):
    """Load ``ssp_path`` with libcosim's own SSP loader and step it with its fixed-step master.

    ``step_size`` None: libcosim takes the osp:FixedStepAlgorithm baseStepSize of the SSD.
    ``parameter_set``: the name of a parameter set shipped in the package. libcosim then loads
    the package's variant SSD ``<name>.ssd`` (SSP 1.0 variants, docs/ssp.md), which binds only
    that set: libcosimc's C API has no parameter-set argument, but loads any ``.ssd`` file of
    an unpacked package. None: SystemStructure.ssd (the default set).
    ``initial_values``: {"component.variable": value} applied with libcosim's
    real/integer/boolean_initial_value, by the variable's type (on top of the bound set).
    ``signals``: "component.variable" names of Real, Integer or Boolean variables (default:
    all Real ones). Returns (time [s], {"component.variable": array}) sampled after every step.
    A failed step raises FtlmError naming the step and its start time; with ``allow_failure``
    the samples before it are returned instead (fewer than the steps asked for).
    """
    if parameter_set is None:
        return _run_libcosim(str(Path(ssp_path).resolve()), ssp_path, stop_time, step_size, signals, initial_values,
                             allow_failure)
    import shutil
    import tempfile

    from ssp.variants import extract_variant

    tmp = tempfile.mkdtemp(prefix="ftlm-libcosim-")
    try:
        ssd = extract_variant(ssp_path, parameter_set, tmp)
        return _run_libcosim(str(ssd), ssp_path, stop_time, step_size, signals, initial_values, allow_failure)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _run_libcosim(load_path: str, ssp_path, stop_time, step_size, signals, initial_values, allow_failure=False):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = (CosimExecution.from_ssp_file(load_path) if step_size is None
          else CosimExecution.from_ssp_file(load_path, step_size=to_nanoseconds(step_size)))
    if ex is None:
        raise FtlmError(f"libcosim could not load {ssp_path}")
    slaves = {i.name.decode(): i.index for i in ex.slave_infos()}
    described = {c: {v.name.decode(): v for v in ex.slave_variables(i)} for c, i in slaves.items()}
    refs = {c: {n: v.reference for n, v in vs.items()} for c, vs in described.items()}
    setters = {CosimVariableType.REAL.value: lambda i, r, x: ex.real_initial_value(i, r, float(x)),
               CosimVariableType.INTEGER.value: lambda i, r, x: ex.integer_initial_value(i, r, int(x)),
               CosimVariableType.BOOLEAN.value: lambda i, r, x: ex.boolean_initial_value(i, r, bool(x))}
    for name, value in (initial_values or {}).items():
        comp, _, var = name.partition(".")
        if comp not in described or var not in described[comp]:
            raise FtlmError(f"libcosim: no variable {name}")
        vtype = described[comp][var].type
        if vtype not in setters:
            raise FtlmError(f"libcosim: {name} is a String variable (not supported)")
        setters[vtype](slaves[comp], refs[comp][var], value)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    h = step_size
    if h is None:
        from ssp.package import SSPPackage

        with SSPPackage(ssp_path) as pkg:
            h = pkg.step_size
    n = max(1, int(round(stop_time / h)))
    real = CosimVariableType.REAL.value
    if signals is None:
        signals = [f"{c}.{v}" for c in slaves for v, d in described[c].items() if d.type == real]
    readers = {CosimVariableType.REAL.value: observer.last_real_values,
               CosimVariableType.INTEGER.value: observer.last_integer_values,
               CosimVariableType.BOOLEAN.value: observer.last_boolean_values}
    groups: dict[tuple[str, int], list[str]] = {}   # (component, type) -> variables
    for s in signals:
        comp, _, var = s.partition(".")
        if comp not in refs or var not in refs[comp]:
            raise FtlmError(f"libcosim: no variable {s}")
        vtype = described[comp][var].type
        if vtype not in readers:
            raise FtlmError(f"libcosim: {s} is a String variable (not supported)")
        groups.setdefault((comp, vtype), []).append(var)
    rows = np.empty((n, len(signals)))
    times = np.empty(n)
    order = [(c, v) for (c, _t), vs in groups.items() for v in vs]
    col = {f"{c}.{v}": i for i, (c, v) in enumerate(order)}
    for k in range(n):
        if not ex.step(1):
            if allow_failure:
                return times[:k], {s: rows[:k, col[s]] for s in signals}
            raise FtlmError(f"libcosim: step {k} (from t = {k * h:.9g} s) failed")
        j = 0
        for (comp, vtype), vars_ in groups.items():
            values = readers[vtype](slaves[comp], [refs[comp][v] for v in vars_])
            rows[k, j:j + len(vars_)] = values
            j += len(vars_)
        times[k] = ex.status().current_time * 1e-9
    return times, {s: rows[:, col[s]] for s in signals}


def run_fmpy_ssp(ssp_path, stop_time: float, step_size: float, parameter_set: str | None = None,
                 overrides: dict[str, float] | None = None):
    """fmpy's own SSP simulator (``fmpy.ssp.simulation.simulate_ssp``).

    fmpy ignores the SSD's ParameterBindings and DefaultExperiment: the step size and stop
    time must be passed, and parameters go in as ``parameter_set`` {"component.variable": value}.
    We pass the SSD-bound set (and ``parameter_set`` / ``overrides`` on top) resolved by our
    reader, so fmpy runs with the same values as ``ftlm run``.
    """
    from fmpy.ssp.simulation import simulate_ssp

    from ssp.package import SSPPackage

    with SSPPackage(ssp_path) as pkg:
        values = {f"{c}.{v}": p.value for (c, v), p in pkg.parameter_values.items()}
        for (c, v), p in pkg.parameter_set_values(parameter_set).items():
            values[f"{c}.{v}"] = p.value
    values.update(overrides or {})
    result = simulate_ssp(str(ssp_path), stop_time=stop_time, step_size=step_size,
                          parameter_set=_FmpyParameterSet(values))
    names = result.dtype.names
    # fmpy labels each row with the step's start time but records the values after the step
    return np.asarray(result[names[0]]) + step_size, {n: np.asarray(result[n]) for n in names[1:]}


class _FmpyParameter:
    __slots__ = ("name", "value", "type", "unit")

    def __init__(self, name, value):
        self.name, self.value = name, value
        self.type = "Boolean" if isinstance(value, bool) else "Integer" if isinstance(value, int) else "Real"
        self.unit = None


class _FmpyParameterSet:
    """What simulate_ssp's parameter_set needs: ``.parameters`` with ``.name``/``.value``,
    names ``component.variable`` (like fmpy.ssp.ssd.read_ssv of one of our .ssv files)."""

    def __init__(self, values: dict):
        self.parameters = [_FmpyParameter(n, v) for n, v in sorted(values.items())]


def values_only_reals_lose(ssp_path, name: str) -> list[tuple[str, object, object]]:
    """The Integer and Boolean values of the package's set ``name`` that differ from the FMUs' start
    values: [("component.variable", value, start value)]. An importer that sets Reals only
    (CoFmuPy 1.0.0: every value through fmi2SetReal) runs these at their start values."""
    from ssp.package import SSPPackage

    lost = []
    with SSPPackage(ssp_path) as pkg:
        for (comp, var), p in sorted(pkg.parameter_set_values(name).items()):
            if p.type not in ("Integer", "Boolean"):
                continue
            start = pkg.components[comp].variables[var].start
            start_value = (str(start).strip() in ("true", "1")) if p.type == "Boolean" else int(start)
            if p.value != start_value:
                lost.append((f"{comp}.{var}", p.value, start_value))
    return lost


def select_set(ssp_path, name: str, out_path) -> list[str]:
    """Write a copy of ``ssp_path`` whose default binding (SystemStructure.ssd) is the shipped set
    ``name`` (``ftlm ssp select``); return the lines that tell the user what each importer does
    with it."""
    from ssp.variants import with_default_variant

    def literal(x):
        return str(x).lower() if isinstance(x, bool) else repr(x)

    with_default_variant(ssp_path, name, out_path)
    lost = values_only_reals_lose(out_path, name)
    cofmupy = (f"CoFmuPy 1.0.0 sets Reals only: it would run {len(lost)} value{'s' if len(lost) != 1 else ''} "
               f"of {name} at the FMUs' start values: "
               + ", ".join(f"{n} = {literal(v)} (start {literal(s)})" for n, v, s in lost)
               if lost else f"CoFmuPy 1.0.0 sets Reals only: {name} has no Integer or Boolean value that "
                            "differs from the FMUs' start values, so it loses nothing")
    return [f"{out_path}: SystemStructure.ssd binds {name}",
            "ftlm run, libcosim and OMSimulator apply it as it is",
            f"Ecos applies a set only when named: ecos simulate --path {out_path} --parameterSet {name} ...",
            f"fmpy's simulate_ssp ignores bindings: pass parameter_set=fmpy.ssp.ssd.read_ssv(<unpacked>/resources/"
            f"{name}.ssv), or ftlm.interop.run_fmpy_ssp(..., parameter_set={name!r})",
            cofmupy]
