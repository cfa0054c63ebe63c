"""FMI Cross-Check bundles of our FMUs (``ftlm build --cross-check``).

Layout (the ``fmus/`` tree of https://github.com/modelica/fmi-cross-check)::

    <out>/fmus/2.0/cs/<platform>/FTLM/<version>/<Model>/     FMI 2.0 (platform: linux64, ...)
    <out>/fmus/3.0/cs/<platform>/FTLM/<version>/<Model>/     FMI 3.0 (platform tuple: x86_64-linux, ...)
        <Model>.fmu
        <Model>_in.csv     input trajectories (only for FMUs with inputs)
        <Model>_ref.csv    reference outputs
        <Model>_ref.opt    StepSize, StartTime, StopTime, RelTol
        ReadMe.md

The inputs come from one closed-loop run of our master (``ftlm_cosim.master``) over
the SSP that contains the FMU as a component, at the FMU's default parameters
(the build refuses if the SSP binds other values): ``<Model>_in.csv`` is what
the FMU received at each communication point. ``<Model>_ref.csv`` is the FMU
replayed alone over those inputs in the master's order (set inputs, read
outputs, step), all Real/Integer/Boolean outputs; the build checks that its
Real outputs equal the closed-loop recording bit for bit. An importer that feeds ``_in.csv`` to the
FMU alone must reproduce ``_ref.csv`` (fmpy: ``python -m fmpy.cross_check
--fmus_dir <out>/fmus --simulate``). A direct-feedthrough FMU (the
controllers) sampled after the step and before the next inputs are set
shows a one-sample lag, well inside the cross-check tolerance band.

The FMI 3.0 bundles come from the FMI 3.0 systems (FTLM_fmi3.ssp, ...); their
``_ref.csv`` holds the scalar outputs (the array outputs repeat them). fmpy
0.3.32's ``python -m fmpy.cross_check`` runner skips 3.0 folders (it keeps only
1.0 and 2.0), so :func:`check_bundle` (fmpy's procedure, with fmpy's
functions) is how they are accepted.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from ftlm_io.atomic import replacing, write_text
from ftlm_io.errors import FtlmError
from ftlm_io.version import version

__all__ = ["VERSION", "TOOL", "bundle_dir", "write_bundle", "write_bundles", "check_bundle", "run_fmpy_cross_check",
           "CROSS_CHECK_STOP_TIME"]

TOOL = "FTLM"
VERSION = version()  # the ftlm release: the cross-check tree's <version> folder
CROSS_CHECK_STOP_TIME = 0.5
CROSS_CHECK_STEP_SIZE = 1e-3


def _write_csv(path: Path, names, rows: np.ndarray) -> None:
    with replacing(path, what="cross-check CSV") as temporary, open(temporary, "w", newline="\n") as f:
        f.write(",".join(f'"{n}"' for n in names) + "\n")
        np.savetxt(f, rows, fmt="%.17g", delimiter=",")


def bundle_dir(out_dir, model: str, fmi_version: int = 2) -> Path:
    import fmpy

    platform = fmpy.platform if fmi_version == 2 else fmpy.platform_tuple
    return Path(out_dir) / "fmus" / f"{fmi_version}.0" / "cs" / platform / TOOL / VERSION / model


def write_bundle(out_dir, model: str, fmu_path: Path, ssp_path: Path, component: str,
                 stop_time: float = CROSS_CHECK_STOP_TIME, step_size: float = CROSS_CHECK_STEP_SIZE,
                 run_cache: dict | None = None, fmi_version: int = 2) -> Path:
    """One bundle folder for ``model`` (the FMU at ``fmu_path``, ``component`` of ``ssp_path``)."""
    from ftlm_cosim.master import simulate
    from ssp.package import SSPPackage

    def _literal(start) -> float:   # a modelDescription start value: a number, or a Boolean's true/false
        text = str(start).strip()
        return {"true": 1.0, "false": 0.0}.get(text) if text in ("true", "false") else float(text)

    with SSPPackage(ssp_path) as pkg:
        comp = pkg.components.get(component)
        if comp is None:
            raise FtlmError(f"cross-check {model}: {ssp_path} has no component {component}")
        for (c, v), p in pkg.parameter_values.items():
            start = comp.variables[v].start if c == component else None
            if c == component and start is not None and _literal(start) != float(p.value):
                raise FtlmError(f"cross-check {model}: {ssp_path} binds {c}.{v} = {p.value}, but the FMU's "
                                f"default is {start}: the bundle's reference must use the defaults")
        inputs = [k.name for k in comp.connectors.values() if k.kind == "input" and k.type == "Real"]
        outputs = [k.name for k in comp.connectors.values() if k.kind == "output" and k.type == "Real"]
    key = (str(ssp_path), stop_time, step_size)
    result = (run_cache or {}).get(key)
    if result is None:
        result = simulate(ssp_path, stop_time=stop_time, step_size=step_size, progress=False)
        if run_cache is not None:
            run_cache[key] = result
    cols = {c: i for i, c in enumerate(result.columns)}
    data = result.data
    u = data[:, [cols[f"{component}.{n}"] for n in inputs]]
    names, ref = _replay(fmu_path, data[:, 0], inputs, u, fmi_version)
    for j, n in enumerate(names):
        col = cols.get(f"{component}.{n}")
        if col is not None and not np.array_equal(ref[:, j], data[:, col]):
            raise FtlmError(f"cross-check {model}: replaying the FMU alone does not reproduce the closed-loop "
                            f"output {n} (max difference {np.abs(ref[:, j] - data[:, col]).max():.3g})")
    target = bundle_dir(out_dir, model, fmi_version)
    step_call = "fmi2DoStep" if fmi_version == 2 else "fmi3DoStep"
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    with replacing(target / f"{model}.fmu", what="cross-check FMU") as temporary:
        shutil.copyfile(fmu_path, temporary)
    if inputs:
        _write_csv(target / f"{model}_in.csv", ["time"] + inputs,
                   data[:, [0] + [cols[f"{component}.{n}"] for n in inputs]])
    _write_csv(target / f"{model}_ref.csv", ["time"] + names, np.column_stack([data[:, 0], ref]))
    write_text(target / f"{model}_ref.opt",
        f"StepSize,{step_size!r}\nStartTime,0.0\nStopTime,{stop_time!r}\nRelTol,0.0001\n")
    write_text(target / "ReadMe.md",
        f"# {model} ({TOOL} {VERSION})\n\n"
        f"FMI {fmi_version}.0 co-simulation FMU exported by the FTLM project (`ftlm build --cross-check`).\n\n"
        f"* Simulate with a fixed communication step of {step_size:g} s from 0 to {stop_time:g} s, default "
        "parameters (no start values changed).\n"
        + (f"* Inputs: `{model}_in.csv` ({', '.join(inputs)}), one row per communication point; hold or "
           "interpolate linearly (the same at the communication points).\n" if inputs else "* No inputs.\n")
        + f"* Reference: `{model}_ref.csv`, the outputs recorded in the closed loop of `{Path(ssp_path).name}` "
        f"(component `{component}`) by the FTLM master at the same communication points.\n"
        + ("* pythonfmu FMU: the importer's process needs a Python 3 with numpy; a non-Python host must "
           "preload libpython (see docs/interop.md).\n" if _is_pythonfmu(fmu_path) else
           "* Native C FMU (sources included): no run-time dependency besides libc and libm.\n")
        + f"* Direct-feedthrough outputs sampled after {step_call}, before the next inputs are set, lag the "
        "reference by one sample; this is within the cross-check tolerance.\n")
    return target


def _replay(fmu_path, times, inputs, u, fmi_version=2):
    """The FMU alone over the recorded inputs, with the master's order at each communication
    point (set inputs, read outputs, then step): (output names, values) of every scalar
    Real/Integer/Boolean (FMI 3.0: Float64/Int32/Boolean) output."""
    from fmpy import extract, read_model_description

    md = read_model_description(str(fmu_path), validate=False)
    var = {v.name: v for v in md.modelVariables}
    types = ("Real", "Integer", "Boolean") if fmi_version == 2 else ("Float64", "Int32", "Boolean")
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type in types and not v.dimensions]
    unzipdir = extract(str(fmu_path))
    if fmi_version == 2:
        from fmpy.fmi2 import FMU2Slave as Slave
    else:
        from fmpy.fmi3 import FMU3Slave as Slave
    fmu = Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="replay")
    rows = np.empty((len(times), len(outs)))
    try:
        fmu.instantiate()
        if fmi_version == 2:
            fmu.setupExperiment(startTime=float(times[0]))
            fmu.enterInitializationMode()
            getters = {"Real": fmu.getReal, "Integer": fmu.getInteger, "Boolean": fmu.getBoolean}
            set_real = fmu.setReal
        else:
            fmu.enterInitializationMode(startTime=float(times[0]))
            getters = {"Float64": fmu.getFloat64, "Int32": fmu.getInt32, "Boolean": fmu.getBoolean}
            set_real = fmu.setFloat64
        fmu.exitInitializationMode()
        vr_in = [var[n].valueReference for n in inputs]
        groups = {t: [i for i, v in enumerate(outs) if v.type == t] for t in types}
        for k, t in enumerate(times):
            if vr_in:
                set_real(vr_in, list(u[k]))
            for typ, idx in groups.items():
                if idx:
                    rows[k, idx] = getters[typ]([outs[i].valueReference for i in idx])
            if k + 1 < len(times):
                fmu.doStep(currentCommunicationPoint=float(t), communicationStepSize=float(times[k + 1] - t))
        fmu.terminate()
    finally:
        try:
            fmu.freeInstance()
        except Exception:
            pass
        shutil.rmtree(unzipdir, ignore_errors=True)
    return [v.name for v in outs], rows


def _is_pythonfmu(fmu_path) -> bool:
    import zipfile

    with zipfile.ZipFile(fmu_path) as zf:
        return "resources/slavemodule.txt" in zf.namelist()


def write_bundles(out_dir, fmus: dict[str, Path], systems: dict[str, Path], replaced: dict[str, Path],
                  fmi_version: int = 2) -> dict[str, Path]:
    """Bundles for every FMU of one FMI version. ``systems``: FTLM, FTLM_PSF -> the SSP of that
    version (FTLM.ssp or FTLM_fmi3.ssp, ...); ``replaced``: native model name -> (SSP with that
    model in a component's place, that component)."""
    plan = {
        "Reference": (systems["FTLM"], "reference"),
        "FixedTimeController": (systems["FTLM"], "controller"),
        "PSFController": (systems["FTLM_PSF"], "controller"),
        "FTLMPlant": (systems["FTLM"], "plant"),
    }
    plan.update(replaced)
    cache: dict = {}
    out = {}
    for model, (ssp, component) in plan.items():
        if model in fmus:
            out[model] = write_bundle(out_dir, model, fmus[model], ssp, component, run_cache=cache,
                                      fmi_version=fmi_version)
    return out


# The acceptance procedure of fmpy.cross_check for one bundle folder, with fmpy's own functions
# only (no FTLM code): read and validate the files, simulate the FMU alone, compare. Run in a
# fresh interpreter so nothing of ours is imported. (`python -m fmpy.cross_check --simulate`
# does the same plus an HTML report with plots, which needs plotly.)
CHECK_SCRIPT = r"""
import json, os, sys
import fmpy
from fmpy.util import read_csv, read_ref_opt_file, validate_result
from fmpy.cross_check import validate_result as validate_band

folder = sys.argv[1]
model = os.path.basename(os.path.normpath(folder))
fmu = os.path.join(folder, model + ".fmu")
md = fmpy.read_model_description(fmu, validate=True, validate_variable_names=True)
inputs = [v.name for v in md.modelVariables if v.causality == "input"]
# scalar outputs: an FMI 3.0 array output (our tau = [tau1, tau2]) repeats scalar ones, and
# fmpy's comparison (fmpy.util.validate_signal) handles scalar signals only
outputs = [v.name for v in md.modelVariables if v.causality == "output" and not getattr(v, "dimensions", None)]
opts = read_ref_opt_file(os.path.join(folder, model + "_ref.opt"))
reference = read_csv(os.path.join(folder, model + "_ref.csv"), variable_names=outputs)
signals = read_csv(os.path.join(folder, model + "_in.csv"), variable_names=inputs) if inputs else None
result = fmpy.simulate_fmu(fmu, validate=False, step_size=opts["StepSize"] or None, stop_time=opts["StopTime"],
                           input=signals, output=list(reference.dtype.names[1:]))
rel_out = validate_result(result=result, reference=reference)
band = validate_band(result, reference, opts["StartTime"], opts["StopTime"])
print(json.dumps({"model": model, "rel_out": float(rel_out), "band_problem": band,
                  "status": "passed" if rel_out < 0.1 and band is None else "failed"}))
"""


def check_bundle(folder, cwd=None, timeout=300) -> dict:
    """fmpy's cross-check acceptance of one bundle folder, in a fresh Python process."""
    proc = subprocess.run([sys.executable, "-c", CHECK_SCRIPT, str(folder)], capture_output=True, text=True,
                          cwd=cwd or folder, timeout=timeout)
    import json

    lines = proc.stdout.strip().splitlines()
    verdict = None
    if lines:
        try:
            verdict = json.loads(lines[-1])
        except ValueError:
            verdict = None
    if verdict is None:
        tail = proc.stderr.strip().splitlines()[-1:] or [f"exit status {proc.returncode}, no output"]
        return {"model": Path(folder).name, "status": "rejected", "error": tail[0]}
    # The verdict is complete once printed. pythonfmu FMUs occasionally crash the interpreter
    # at exit, after fmpy has freed the instance (seen about once in 40 runs of
    # FixedTimeController, "corrupted double-linked list"; never with the native FMUs):
    # report it, but do not count it against the result.
    verdict["exit_status"] = proc.returncode
    return verdict


def run_fmpy_cross_check(fmus_dir, result_dir, cwd=None, timeout=600) -> dict[str, str]:
    """Run ``python -m fmpy.cross_check --simulate`` over ``fmus_dir`` in a fresh process (needs
    plotly for its plots); model name -> 'passed' | 'failed' | 'rejected' | 'missing'."""
    fmus_dir, result_dir = Path(fmus_dir), Path(result_dir)
    report = result_dir / "report.html"
    result_dir.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([sys.executable, "-m", "fmpy.cross_check", "--fmus_dir", str(fmus_dir),
                           "--result_dir", str(result_dir), "--report", str(report), "--simulate"],
                          capture_output=True, text=True, cwd=cwd, timeout=timeout)
    if proc.returncode != 0:
        raise FtlmError(f"fmpy.cross_check failed: {proc.stderr.strip().splitlines()[-1:]}")
    status = {}
    for fmu in fmus_dir.rglob("*.fmu"):
        status[fmu.stem] = "missing"
    for marker in ("passed", "failed", "rejected"):
        for f in result_dir.rglob(marker):
            status[f.parent.name] = marker
    return status


def read_ref_opt(path) -> dict:
    """The ``_ref.opt`` file as fmpy reads it (fmpy.util.read_ref_opt_file)."""
    from fmpy.util import read_ref_opt_file

    return read_ref_opt_file(str(path))
