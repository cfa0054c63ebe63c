"""Arguments and handler of ``ftlm sweep`` (registered by ftlm/cli.py)."""

from __future__ import annotations

from pathlib import Path

from ftlm_batch.workers import usable_cores
from ftlm_io.errors import FtlmError
from ftlm_io.options import check_numbers


EXAMPLES_DIR = Path(__file__).resolve().parent / "examples"


def examples() -> dict[str, Path]:
    """The example specs shipped in the package: name (file stem) -> path."""
    return {p.stem: p for p in sorted(EXAMPLES_DIR.glob("*.toml"))}


def example_spec(name: str) -> Path:
    found = examples()
    if name not in found:
        raise FtlmError(f"sweep: no example spec {name!r} (shipped: {', '.join(found) or 'none'})")
    return found[name]


def add_arguments(p) -> None:
    p.add_argument("spec", nargs="?", type=Path, help="sweep spec (TOML; see docs/batch.md)")
    p.add_argument("--example", metavar="NAME",
                   help="run a spec shipped with ftlm (ftlm/examples/NAME.toml; e.g. sweep_robustness)")
    p.add_argument("--preset", choices=["settling", "shaping-sensitivity"],
                   help="settling: settling time vs initial tracking error, fixed-time vs PSF, against T_max; "
                        "shaping-sensitivity: the shaped scenario's targets with the shaper's modes and the "
                        "plant off (docs/reproduction.md)")
    p.add_argument("--workers", type=int, default=None,
                   help=f"local worker processes (default and most: the cores this process may use, "
                        f"{usable_cores()})")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster (e.g. tcp://host:8786)")
    p.add_argument("--timeout", type=float, default=None,
                   help="seconds per run; a run over it is recorded as timeout and its worker killed and replaced")
    p.add_argument("--retry-failed", action="store_true", help="re-run the runs recorded as failed or timeout")
    p.add_argument("--output", type=Path, default=None, help="results folder (overrides the spec's [output] path)")
    p.add_argument("--quiet", action="store_true")
    g = p.add_argument_group("presets")
    g.add_argument("--points", type=int, default=10,
                   help="settling: initial errors from 5 %% to 95 %% of k_b (default 10)")
    g.add_argument("--stop-time", type=float, default=None,
                   help="seconds per run (default: settling 10, shaping-sensitivity 20)")
    g.add_argument("--step-size", type=float, default=1e-3)
    g.add_argument("--band-deg", type=float, default=0.5, help="settling band (default 0.5 deg)")
    g.add_argument("--parameters", default=None,
                   help="parameter set (default: settling paper-simulation, shaping-sensitivity shaped)")
    g.add_argument("--build-dir", type=Path, default=Path("build"), help="where FTLM.ssp and FTLM_PSF.ssp are "
                   "(built there if missing)")


def _check_preset_targets(spec, names) -> None:
    """The folder and the files a preset writes after its runs, checked before the first run."""
    from ftlm_io.atomic import check_folder, check_target

    check_folder(spec.output, spec.ssps, "sweep results")
    for name in names:
        check_target(spec.output / name, spec.ssps, "sweep report")


def run(args) -> int:
    from ftlm_batch.sweep import run_sweep
    from ftlm_batch.spec import load_spec

    def say(text):
        if not args.quiet:
            print(f"ftlm sweep: {text}", flush=True)

    # the options' numbers before anything is read or run (a spec's own: ftlm_batch.spec); the
    # presets' runs start at 0 and their step count is known here
    preset_stop = {"settling": 10.0, "shaping-sensitivity": 20.0}.get(args.preset)
    stop = args.stop_time if args.stop_time is not None else preset_stop
    from ftlm_batch.sweep import RECORDED_COLUMNS

    check_numbers(workers=args.workers, timeout=args.timeout, points=args.points, band_deg=args.band_deg,
                  step_size=args.step_size, stop_time=stop, start_time=0.0 if args.preset else None,
                  values_per_step=RECORDED_COLUMNS, output_format="memory", force=None)
    if sum(bool(x) for x in (args.spec, args.example, args.preset)) > 1:
        raise FtlmError("sweep: give one of a SPEC file, --example or --preset")
    if args.example:
        args.spec = example_spec(args.example)
    if not args.preset and not args.spec:
        raise FtlmError("sweep: give a SPEC file (TOML), --example NAME or --preset settling|shaping-sensitivity")
    from .parameter_sets import PARAMETER_SETS

    common = dict(workers=args.workers, scheduler=args.scheduler, timeout=args.timeout,
                  retry_failed=args.retry_failed, quiet=args.quiet, parameter_sets=PARAMETER_SETS)
    if args.preset:
        ssps = [args.build_dir / "FTLM.ssp", args.build_dir / "FTLM_PSF.ssp"]
        if not all(p.is_file() for p in ssps):
            from .build import build_all

            say(f"building FMUs and SSPs into {args.build_dir}")
            build_all(args.build_dir)
    if args.preset == "shaping-sensitivity":
        from .studies.shaping_sensitivity import score, sensitivity_runs, sensitivity_spec, write_outputs

        spec = sensitivity_spec(args.build_dir, args.output, args.parameters or "shaped",
                                stop, args.step_size)
        _check_preset_targets(spec, ("sensitivity.png", "sensitivity.md", "sensitivity.json"))
        runs, keys = sensitivity_runs(spec)
        report = run_sweep(spec, runs, extra_keys=keys, **common)
        say(str(report))
        out = write_outputs(score(report.rows, spec), spec)
        for line in out["lines"]:
            say(f"  {line}")
        say(f"wrote {out['figure']}, {out['report']}, {report.summary_path}")
        return 0
    if args.preset == "settling":
        from .studies.settling import settling_runs, settling_spec, write_settling_outputs

        spec = settling_spec(args.build_dir, args.output or Path("results/sweep-settling"),
                             args.parameters or "paper-simulation",
                             stop, args.step_size, args.band_deg)
        _check_preset_targets(spec, ("settling_time.png", "settling.md"))
        runs = settling_runs(spec, args.points)
        report = run_sweep(spec, runs, extra_keys=("plant.theta1_0", "plant.theta2_0"), **common)
        say(str(report))
        out = write_settling_outputs(report.rows, spec, args.points)
        say(f"verdict: {out['verdict']}")
        for line in out["lines"]:
            say(f"  {line}")
        say(f"wrote {out['figure']}, {out['report']}, {report.summary_path}")
        return 0
    spec = load_spec(args.spec)
    if args.output is not None:
        spec.output = args.output
    report = run_sweep(spec, **common)
    say(str(report))
    parquet = ", runs.parquet" if report.parquet_path is not None else ""
    say(f"wrote {spec.output / 'runs.csv'}{parquet}, {report.summary_path.name}"
        + (f", {report.plot_path.name}" if report.plot_path else ""))
    return 0
