"""The sweep spec (``ftlm sweep SPEC.toml``): parsing, validation, expansion into runs.

Spec shape (docs/batch.md)::

    ssp = "build/FTLM.ssp"            # or a list: every sample runs on each SSP
    parameter_set = "paper-simulation"
    stop_time = 20.0
    step_size = 0.001
    coupling = "gauss-seidel"         # or "jacobi" (ftlm run --coupling)
    seed = 1
    samples = 50                      # random draws, combined with the grid
    timeout = 120                     # optional, seconds per run (--timeout overrides)
    [set]                             # optional: fixed values for every run
    "reference.amplitude_1" = 0.0
    [grid]
    "plant.Ks2" = [2.0, 2.5, 3.0]
    step_size = [0.001, 0.002]        # experiment settings may be swept too: step_size,
    coupling = ["gauss-seidel", "jacobi"]   # coupling, parameter_set (names without a dot)
    [random]
    "plant.b_r1" = { dist = "uniform", low = 0.5, high = 1.5 }
    [output]
    path = "results/sweep"
    band_deg = 0.5                    # optional: tracking band of the settling metric

Paths (``ssp``, ``output.path``) are relative to the current directory, like
every other ``ftlm`` path argument.  Every error is one :class:`FtlmError`
line naming the spec file, the table and the key.

Runs: the Cartesian product of the grid (keys in spec order), times
``samples`` random draws (1 when there is no [random]), times the SSPs.  Draw
``s`` of key ``k`` comes from its own generator seeded with
``(seed, crc of k, s)``: the same spec gives the same values, adding a key or
samples does not change the draws already made.

A swept experiment setting (``step_size``, ``coupling``, ``parameter_set`` in [grid])
applies to its run instead of the spec's value (``RunSpec.experiment``); it is a column
of the results like a swept parameter.
"""

from __future__ import annotations

import difflib
import functools
import hashlib
import itertools
import json
import math
import sys
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ftlm_io.errors import FtlmError

try:  # Python 3.11+
    import tomllib as _toml
except ModuleNotFoundError:  # pragma: no cover - Python 3.10: the tomli backport
    import tomli as _toml

__all__ = ["SweepSpec", "RunSpec", "Distribution", "load_spec", "parse_spec", "expand_runs",
           "validate_names", "run_id", "count_runs", "check_run_count", "MAX_RUNS", "EXPERIMENT_KEYS"]

# The most runs one sweep may have: checked (with Python integers, no overflow) before any run
# is expanded, so a grid of 10^9 points is refused at once instead of filling the memory. At
# a few seconds per run this is days of work on a workstation; split larger studies.
MAX_RUNS = 100_000

TOP_KEYS = {"ssp", "parameter_set", "stop_time", "step_size", "coupling", "seed", "samples", "timeout",
            "set", "grid", "random", "output"}
#: experiment settings a run may set for itself (swept in [grid]; a RunSpec's ``experiment``)
EXPERIMENT_KEYS = ("parameter_set", "step_size", "coupling")
OUTPUT_KEYS = {"path", "band_deg"}
DISTRIBUTIONS = {
    # name -> (required fields, optional fields)
    "uniform": ({"low", "high"}, set()),
    "loguniform": ({"low", "high"}, set()),
    "normal": ({"mean", "std"}, set()),
    "lognormal": ({"mean", "sigma"}, set()),
    "randint": ({"low", "high"}, set()),     # integers, both ends included
    "choice": ({"values"}, set()),
}


@dataclass(frozen=True)
class Distribution:
    key: str
    dist: str
    args: dict

    def draw(self, seed: int, sample: int):
        """Draw ``sample`` of this key: deterministic, independent of other keys."""
        # the whole seed (any integer >= 0: seeds below 2^32 draw what they always drew)
        rng = np.random.default_rng([int(seed), zlib.crc32(self.key.encode()), int(sample)])
        a = self.args
        if self.dist == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(a["low"]), math.log(a["high"]))))
        if self.dist == "normal":
            return float(rng.normal(a["mean"], a["std"]))
        if self.dist == "lognormal":
            return float(rng.lognormal(a["mean"], a["sigma"]))
        if self.dist == "randint":
            return int(rng.integers(a["low"], a["high"], endpoint=True))
        values = a["values"]
        return values[int(rng.integers(0, len(values)))]


@dataclass
class SweepSpec:
    source: str                          # label for messages (the spec file name)
    ssps: list[Path]
    parameter_set: str | None = None
    stop_time: float | None = None
    step_size: float | None = None
    coupling: str | None = None          # None: the master's default (Gauss-Seidel)
    seed: int = 0
    samples: int = 0
    timeout: float | None = None
    fixed: dict = field(default_factory=dict)     # [set]
    grid: dict = field(default_factory=dict)      # key -> list of values
    random: dict = field(default_factory=dict)    # key -> Distribution
    output: Path = Path("results/sweep")
    band_deg: float = 0.5
    # filled by validate_names: SSP path -> keys it does not declare (not applied there)
    skipped: dict = field(default_factory=dict)
    # extra label columns (presets), in order
    label_keys: tuple = ()

    @property
    def swept_keys(self) -> list[str]:
        return list(self.grid) + [k for k in self.random if k not in self.grid]


@dataclass(frozen=True)
class RunSpec:
    index: int
    run_id: str
    ssp: Path
    controller: str                  # the SSP's file stem (FTLM, FTLM_PSF)
    grid_index: int
    sample: int
    values: dict                     # swept key -> value (the row's parameter columns)
    overrides: dict                  # everything applied: [set] + swept values (+ preset)
    labels: dict = field(default_factory=dict)
    experiment: dict = field(default_factory=dict)   # EXPERIMENT_KEYS this run sets for itself

    def setting(self, spec: "SweepSpec", name: str):
        """The run's experiment setting ``name`` (EXPERIMENT_KEYS): its own, else the spec's."""
        return self.experiment[name] if name in self.experiment else getattr(spec, name)


def _number(value, where, *, integer=False, positive=False, allow_none=False):
    if value is None and allow_none:
        return None
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok or (not integer and not math.isfinite(value)):
        raise FtlmError(f"{where}: expected {'an integer' if integer else 'a finite number'}, got {value!r}")
    if positive and not value > 0:
        raise FtlmError(f"{where}: must be > 0, got {value!r}")
    return value


def load_spec(path) -> SweepSpec:
    path = Path(path)
    if not path.is_file():
        raise FtlmError(f"{path}: spec file not found")
    try:
        with open(path, "rb") as f:
            data = _toml.load(f)
    except _toml.TOMLDecodeError as e:
        raise FtlmError(f"{path}: not valid TOML: {e}") from None
    except UnicodeDecodeError as e:   # TOML is UTF-8
        raise FtlmError(f"{path}: not valid TOML: not UTF-8 text (byte {e.start}: {e.reason})") from None
    except OSError as e:
        raise FtlmError(f"{path}: cannot read the spec: {e.strerror or e}") from None
    return parse_spec(data, path.name)


def parse_spec(data: dict, source: str = "spec") -> SweepSpec:
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise FtlmError(f"{source}: unknown key(s) {', '.join(unknown)} (allowed: {', '.join(sorted(TOP_KEYS))})")
    if "ssp" not in data:
        raise FtlmError(f"{source}: missing key 'ssp' (an SSP file or a list of them)")
    ssp = data["ssp"]
    ssps = [ssp] if isinstance(ssp, str) else ssp
    if not isinstance(ssps, list) or not ssps or not all(isinstance(s, str) and s for s in ssps):
        raise FtlmError(f"{source}: ssp: expected a path or a non-empty list of paths, got {ssp!r}")
    if len(set(Path(s).name for s in ssps)) != len(ssps):
        raise FtlmError(f"{source}: ssp: two SSPs with the same file name ({', '.join(ssps)}); "
                        "runs are identified by the file name")
    ps = data.get("parameter_set")
    if ps is not None and not (isinstance(ps, str) and ps):
        raise FtlmError(f"{source}: parameter_set: expected a name or a .ssv path, got {ps!r}")
    spec = SweepSpec(source=source, ssps=[Path(s) for s in ssps], parameter_set=ps)
    spec.stop_time = _number(data.get("stop_time"), f"{source}: stop_time", positive=True, allow_none=True)
    spec.step_size = _number(data.get("step_size"), f"{source}: step_size", positive=True, allow_none=True)
    spec.timeout = _number(data.get("timeout"), f"{source}: timeout", positive=True, allow_none=True)
    if "coupling" in data:
        spec.coupling = _coupling(data["coupling"], f"{source}: coupling")
    spec.seed = _number(data.get("seed", 0), f"{source}: seed", integer=True)
    if spec.seed < 0:   # was reduced mod 2^32 without a word (-1 drew what 4294967295 draws)
        raise FtlmError(f"{source}: seed: must be a whole number >= 0, got {spec.seed}")
    spec.samples = _number(data.get("samples", 0), f"{source}: samples", integer=True)
    if spec.samples < 0:
        raise FtlmError(f"{source}: samples: must be >= 0, got {spec.samples}")

    for table in ("set", "grid", "random", "output"):
        if table in data and not isinstance(data[table], dict):
            raise FtlmError(f"{source}: [{table}] must be a table")
    for key, value in data.get("set", {}).items():
        _check_key(key, f"{source}: [set]")
        spec.fixed[key] = _scalar(value, f"{source}: [set] {key}")
    for key, values in data.get("grid", {}).items():
        where = f"{source}: [grid] {key}"
        if key not in EXPERIMENT_KEYS:
            _check_key(key, f"{source}: [grid]")
        if not isinstance(values, list) or not values:
            raise FtlmError(f"{where}: expected a non-empty list of values, got {values!r}")
        spec.grid[key] = [_experiment_value(key, v, where) if key in EXPERIMENT_KEYS else _scalar(v, where)
                          for v in values]
    for key, d in data.get("random", {}).items():
        _check_key(key, f"{source}: [random]")
        spec.random[key] = _distribution(key, d, f"{source}: [random] {key}")
    for key in spec.random:
        if key in spec.grid:
            raise FtlmError(f"{source}: {key} is in both [grid] and [random]")
    for key in spec.fixed:
        if key in spec.grid or key in spec.random:
            raise FtlmError(f"{source}: {key} is in [set] and also swept")
    if spec.random and spec.samples == 0:
        raise FtlmError(f"{source}: [random] has {len(spec.random)} key(s) but samples = 0: set samples >= 1")
    if spec.samples and not spec.random:
        raise FtlmError(f"{source}: samples = {spec.samples} but [random] is empty (the grid runs once per point)")
    out = data.get("output", {})
    bad = sorted(set(out) - OUTPUT_KEYS)
    if bad:
        raise FtlmError(f"{source}: [output]: unknown key(s) {', '.join(bad)} (allowed: {', '.join(sorted(OUTPUT_KEYS))})")
    if "path" in out:
        if not isinstance(out["path"], str) or not out["path"]:
            raise FtlmError(f"{source}: [output] path: expected a folder path, got {out['path']!r}")
        spec.output = Path(out["path"])
    if "band_deg" in out:
        spec.band_deg = _number(out["band_deg"], f"{source}: [output] band_deg", positive=True)
    check_run_count(count_runs(spec), f"{source}: grid " + " x ".join(
        [str(len(v)) for v in spec.grid.values()] + ([f"{spec.samples} samples"] if spec.random else [])
        + ([f"{len(spec.ssps)} SSPs"] if len(spec.ssps) > 1 else [])))
    return spec


def count_runs(spec: SweepSpec) -> int:
    """How many runs ``spec`` expands into (computed, not expanded)."""
    return math.prod(len(v) for v in spec.grid.values()) * (spec.samples if spec.random else 1) * len(spec.ssps)


def check_run_count(count: int, where: str) -> None:
    if count > MAX_RUNS:
        raise FtlmError(f"{where}: {count} runs, more than the limit of {MAX_RUNS} runs per sweep "
                        "(ftlm_batch.spec.MAX_RUNS): split the study into several sweeps")


def _check_key(key, where):
    comp, sep, var = key.partition(".")
    if not sep or not comp or not var:
        raise FtlmError(f"{where} {key!r}: expected 'component.variable' (e.g. plant.Ks2)"
                        + (f", or in [grid] one of {', '.join(EXPERIMENT_KEYS)}" if "[grid]" in where else ""))


def _coupling(value, where):
    from ftlm_cosim.master import COUPLINGS

    if value not in COUPLINGS:
        raise FtlmError(f"{where}: expected one of {', '.join(COUPLINGS)}, got {value!r}")
    return value


def _experiment_value(key, value, where):
    if key == "coupling":
        return _coupling(value, where)
    if key == "step_size":
        return float(_number(value, where, positive=True))
    if not (isinstance(value, str) and value):
        raise FtlmError(f"{where}: expected a parameter set name or a .ssv path, got {value!r}")
    return value


def _scalar(value, where):
    if isinstance(value, bool) or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise FtlmError(f"{where}: value {value!r} is not finite")
        return value
    raise FtlmError(f"{where}: expected a number, boolean or string, got {value!r}")


def _distribution(key, d, where) -> Distribution:
    if not isinstance(d, dict):
        raise FtlmError(f"{where}: expected an inline table like {{ dist = \"uniform\", low = 0.5, high = 1.5 }}")
    name = d.get("dist")
    if name not in DISTRIBUTIONS:
        raise FtlmError(f"{where}: unknown distribution {name!r} (known: {', '.join(DISTRIBUTIONS)})")
    required, optional = DISTRIBUTIONS[name]
    given = set(d) - {"dist"}
    missing, extra = sorted(required - given), sorted(given - required - optional)
    if missing:
        raise FtlmError(f"{where}: distribution {name!r} needs {', '.join(missing)}")
    if extra:
        raise FtlmError(f"{where}: distribution {name!r} has no parameter(s) {', '.join(extra)} "
                        f"(expected {', '.join(sorted(required | optional))})")
    args = {k: d[k] for k in given}
    if name == "choice":
        if not isinstance(args["values"], list) or not args["values"]:
            raise FtlmError(f"{where}: choice needs a non-empty list 'values'")
        args["values"] = [_scalar(v, where) for v in args["values"]]
        return Distribution(key, name, args)
    integer = name == "randint"
    for k in args:
        _number(args[k], f"{where}: {k}", integer=integer)
    if name in ("uniform", "loguniform", "randint") and not args["low"] < args["high"]:
        raise FtlmError(f"{where}: needs low < high, got low = {args['low']!r}, high = {args['high']!r}")
    if name == "loguniform" and not args["low"] > 0:
        raise FtlmError(f"{where}: loguniform needs low > 0, got {args['low']!r}")
    if name == "normal" and not args["std"] > 0:
        raise FtlmError(f"{where}: normal needs std > 0, got {args['std']!r}")
    if name == "lognormal" and not args["sigma"] > 0:
        raise FtlmError(f"{where}: lognormal needs sigma > 0, got {args['sigma']!r}")
    return Distribution(key, name, args)


# -- names against the SSPs ---------------------------------------------------------------
def _where_of(spec: SweepSpec, key: str) -> str:
    table = "set" if key in spec.fixed else "grid" if key in spec.grid else "random" if key in spec.random else "preset"
    return f"{spec.source}: [{table}] {key}"


def _name_problem(pkg, key: str) -> str | None:
    """None if ``key`` is a settable parameter of ``pkg``, else why not (with suggestions)."""
    comp, _, var = key.partition(".")
    if comp not in pkg.components:
        return f"no component {comp!r} in {pkg.path.name} (components: {', '.join(pkg.components)})"
    variables = pkg.components[comp].variables
    if var in variables:
        v = variables[var]
        if v.causality != "parameter":
            return f"{comp}.{var} is not a parameter of {pkg.path.name} (causality {v.causality})"
        return None
    params = [n for n, v in variables.items() if v.causality == "parameter"]
    per_joint = [n for n in params if n.rstrip("_") != var and n.startswith(var) and n[len(var):].lstrip("_").isdigit()]
    if per_joint:
        hint = "per joint: " + ", ".join(f"{comp}.{n}" for n in per_joint)
    else:
        close = difflib.get_close_matches(var, params, n=4, cutoff=0.6)
        hint = ("did you mean " + ", ".join(f"{comp}.{n}" for n in close) + "?") if close else \
            f"see `ftlm info {pkg.path}`"
    return f"component {comp} of {pkg.path.name} has no parameter {var!r} ({hint})"


def _check_values(pkg, key: str, spec: SweepSpec) -> None:
    """Every value the spec gives ``key`` fits its variable's type (ssp.values): a float grid
    on an Integer parameter is refused here, not truncated in every run."""
    from ssp.values import fit_value, parse_value

    comp, _, name = key.partition(".")
    var = pkg.components[comp].variables[name]
    where = _where_of(spec, key)
    if key in spec.fixed:
        values = [spec.fixed[key]]
    elif key in spec.grid:
        values = spec.grid[key]
    elif key in spec.random:
        d = spec.random[key]
        if d.dist == "choice":
            values = d.args["values"]
        elif d.dist == "randint":
            values = [d.args["low"], d.args["high"]]
        elif var.type != "Real":
            raise FtlmError(f"{where}: distribution {d.dist!r} draws non-integral numbers, but {key} is "
                            f"{var.type} in {pkg.path.name}: use randint or choice")
        else:
            values = []
    else:
        values = []
    for value in values:
        fit_value(var, parse_value(var, value, where) if isinstance(value, str) else value,
                  f"{where} (in {pkg.path.name})")


def validate_names(spec: SweepSpec, extra_keys=(), warn=True, extra_sets=(), values_per_step=0) -> None:
    """Every key must be a parameter of at least one SSP, before anything runs.

    A key that some SSPs of a list do not declare (e.g. a fixed-time gain in a
    sweep over both controllers) is not applied on those (noted on stderr).
    Also checks that the SSPs and the parameter sets (the spec's, swept ones and
    ``extra_sets``) open, and the experiment's numbers (with ``values_per_step``, the values
    a run holds per step: its size in memory, refused above ftlm_io.options.MAX_OUTPUT_BYTES).
    """
    from ftlm_cosim.master import experiment
    from ssp.package import SSPPackage

    keys = [k for k in list(spec.fixed) + spec.swept_keys + list(extra_keys) if k not in EXPERIMENT_KEYS]
    problems: dict[str, list[str]] = {k: [] for k in keys}
    spec.skipped = {}
    sets = [spec.parameter_set] + list(spec.grid.get("parameter_set", ())) + list(extra_sets)
    for path in spec.ssps:
        if not path.is_file():
            raise FtlmError(f"{spec.source}: ssp {str(path)!r}: file not found (build it with `ftlm build`)")
        with SSPPackage(path) as pkg:
            for name in dict.fromkeys(sets):
                try:
                    pkg.parameter_set_values(name)
                except FtlmError as e:
                    raise FtlmError(f"{spec.source}: parameter_set: {e}") from None
            steps = [spec.step_size] + list(spec.grid.get("step_size", ()))
            for step_size in dict.fromkeys(steps):
                try:   # the experiment's numbers (stop_time 1e308, step_size 5e-324): once, not in every run
                    experiment(pkg, None, spec.stop_time, step_size, values_per_step, "memory", None)
                except FtlmError as e:
                    raise FtlmError(f"{spec.source}: {path.name}: {e}") from None
            for k in keys:
                p = _name_problem(pkg, k)
                if p:
                    problems[k].append(p)
                    spec.skipped.setdefault(path, []).append(k)
                else:
                    _check_values(pkg, k, spec)
    for k in keys:
        if len(problems[k]) == len(spec.ssps):
            raise FtlmError(f"{_where_of(spec, k)}: {problems[k][0]}")
    if warn:
        for path, ks in spec.skipped.items():
            sys.stderr.write(f"ftlm sweep: note: {path.name} does not declare {', '.join(ks)}: not applied there\n")


# -- expansion -----------------------------------------------------------------------------
def _canonical(value):
    if isinstance(value, float):
        return repr(value)
    return value


@functools.lru_cache(maxsize=None)
def _file_digest(path: str, size: int, mtime_ns: int) -> str:
    """sha256 of a file's bytes (cached per path, size and modification time)."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest() if hasattr(hashlib, "file_digest") \
            else hashlib.sha256(f.read()).hexdigest()


def ssp_digest(ssp: Path) -> str:
    """The SSP file's content digest: a rebuilt model is a different model."""
    stat = Path(ssp).stat()
    return _file_digest(str(Path(ssp).resolve()), stat.st_size, stat.st_mtime_ns)


def run_id(ssp: Path, spec: SweepSpec, overrides: dict, labels: dict | None = None,
           experiment: dict | None = None) -> str:
    """Stable id of a run: the SSP file (name and content), experiment (the spec's, then the
    run's own settings), every value applied (16 hex digits)."""
    doc = {
        "ssp": Path(ssp).name,
        "ssp_sha256": ssp_digest(ssp),
        "parameter_set": spec.parameter_set,
        "stop_time": _canonical(spec.stop_time),
        "step_size": _canonical(spec.step_size),
        "band_deg": _canonical(spec.band_deg),
        "overrides": {k: _canonical(v) for k, v in sorted(overrides.items())},
        "labels": {k: _canonical(v) for k, v in sorted((labels or {}).items())},
    }
    if spec.coupling is not None:     # only when set: ids of earlier sweeps stay valid
        doc["coupling"] = spec.coupling
    if experiment:
        doc["experiment"] = {k: _canonical(v) for k, v in sorted(experiment.items())}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def expand_runs(spec: SweepSpec) -> list[RunSpec]:
    grid_keys = list(spec.grid)
    points = list(itertools.product(*(spec.grid[k] for k in grid_keys))) if grid_keys else [()]
    n_samples = spec.samples if spec.random else 1
    runs: list[RunSpec] = []
    for gi, point in enumerate(points):
        for s in range(n_samples):
            values = dict(zip(grid_keys, point))
            for k, d in spec.random.items():
                values[k] = d.draw(spec.seed, s)
            experiment = {k: v for k, v in values.items() if k in EXPERIMENT_KEYS}
            for ssp in spec.ssps:
                skipped = set(spec.skipped.get(ssp, ()))
                overrides = {k: v for k, v in {**spec.fixed, **values}.items()
                             if k not in skipped and k not in EXPERIMENT_KEYS}
                runs.append(RunSpec(index=len(runs), run_id=run_id(ssp, spec, overrides, experiment=experiment),
                                    ssp=ssp, controller=ssp.stem, grid_index=gi, sample=s if spec.random else -1,
                                    values=values, overrides=overrides, experiment=experiment))
    return runs
