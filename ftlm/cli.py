"""The ``ftlm`` command: build, run, info, ssp select, compare, sweep, study, bench."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
import traceback
from pathlib import Path

from .studies import compare

from ftlm_cosim.master import COUPLINGS
from ftlm_io.errors import FtlmError
from ftlm_io.options import add_force_option, check_numbers
from ftlm_io.version import generation_tool

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ftlm", description="FTLM co-simulation: build and run SSP packages")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--version", action="version", version=generation_tool(),
                   help="print the release of ftlm (stamped into every FMU, SSP and result file) and exit")
    sub = p.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="build the FMUs (FMI 2.0 and 3.0) and the SSP packages FTLM.ssp, "
                                      "FTLM_PSF.ssp and their FMI 3.0 twins FTLM_fmi3.ssp, FTLM_PSF_fmi3.ssp")
    b.add_argument("--output-dir", default="build", type=Path)
    b.add_argument("--fmi", choices=("2", "3", "both"), default="both",
                   help="FMI version(s) to build: 2 (OUTPUT_DIR/fmus), 3 (OUTPUT_DIR/fmus3) or both "
                        "(default; docs/interop.md)")
    b.add_argument("--cross-check", action="store_true",
                   help="also write FMI Cross-Check bundles under OUTPUT_DIR/cross-check/fmus/ (docs/interop.md)")

    r = sub.add_parser("run", help="simulate an SSP package")
    r.add_argument("ssp", type=Path)
    r.add_argument("--parameters", metavar="NAME|FILE.ssv",
                   help="parameter set shipped in the SSP (e.g. paper-experiment) or a .ssv file")
    r.add_argument("--stop-time", type=float)
    r.add_argument("--step-size", type=float)
    r.add_argument("--coupling", choices=COUPLINGS, default=None,
                   help="gauss-seidel (default): the controller's torque at t from the plant's outputs at t; "
                        "jacobi: outputs exchanged after the step, as libcosim and fmpy's simulate_ssp do "
                        "(a one-step delay through the controller)")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="component.variable=value")
    r.add_argument("--output", type=Path, help="result file: fmpy's CSV format (default: <ssp stem>.csv), or "
                   "Parquet with the same columns when the name ends in .parquet")
    r.add_argument("--signals", nargs="+", metavar="component.connector")
    r.add_argument("--quiet", action="store_true")
    r.add_argument("--replace", metavar="COMPONENT=PATH.fmu",
                   help="put this FMI 2.0 or 3.0 co-simulation FMU in COMPONENT's place (interface checked first)")
    r.add_argument("--map", dest="mapping", action="append", default=[], metavar="ours=theirs",
                   help="with --replace: our variable name -> the new FMU's ('ours=' leaves it unconnected)")
    r.add_argument("--save", type=Path, metavar="NEW.ssp", help="with --replace: keep the modified SSP here")
    r.add_argument("--strict", action="store_true",
                   help="with --replace: refuse the FMU if it lacks a parameter bound for the component "
                        "(default: drop those parameters with a warning)")
    add_force_option(r)

    i = sub.add_parser("info", help="describe an SSP package")
    i.add_argument("ssp", type=Path)

    s = sub.add_parser("ssp", help="change an SSP package: select (make a shipped parameter set its default binding)")
    ssp_sub = s.add_subparsers(dest="ssp_command", required=True)
    sel = ssp_sub.add_parser("select", help="write a copy of an SSP whose default binding (SystemStructure.ssd) is "
                                            "the shipped parameter set NAME, for importers that apply only the default")
    sel.add_argument("ssp", type=Path)
    sel.add_argument("name", metavar="NAME", help="a parameter set shipped in the SSP (ftlm info lists them)")
    sel.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.ssp",
                     help="the new SSP (never the input)")

    c = sub.add_parser("compare", help="the main job: run both controllers, write metrics and figures")
    compare.add_arguments(c)
    add_force_option(c)

    from . import sweep_cli

    w = sub.add_parser("sweep", help="batch runs: parameter grid / Monte Carlo from a TOML spec, or --preset settling")
    sweep_cli.add_arguments(w)

    from .studies import interop_matrix, robustness

    y = sub.add_parser("study", help="studies: robustness (coupling x step size map, docs/robustness.md), "
                                      "interop (every importer x SSP x parameter set, docs/interop.md)")
    studies = y.add_subparsers(dest="study", required=True)
    robustness.add_arguments(studies.add_parser("robustness", help="the map of docs/robustness.md"),
                             positional=False)
    interop_matrix.add_arguments(studies.add_parser(
        "interop", help="run every SSP we build with every shipped set in ours, libcosim, fmpy, Ecos and "
                        "CoFmuPy; write the matrix (docs/interop.md, 'The interop matrix')"))

    from . import bench

    k = sub.add_parser("bench", help="benchmark the closed loop: ftlm run against the FMUs' own costs, fmpy, libcosim, floor")
    bench.add_arguments(k)

    h = sub.add_parser("host-env", help="print the export lines a non-Python host needs to run our pythonfmu FMUs "
                                        "(eval \"$(ftlm host-env)\"; docs/interop.md)")
    h.add_argument("--shell", choices=("posix", "powershell", "cmd"), default="posix",
                   help="posix (default: export lines for eval), powershell (pipe to Out-String | "
                        "Invoke-Expression) or cmd (save as a .cmd file and call it)")
    return p


def _cmd_build(args):
    from .build import build_all

    versions = (2, 3) if args.fmi == "both" else (int(args.fmi),)
    for path in build_all(Path(args.output_dir), cross_check=args.cross_check, fmi_versions=versions).values():
        print(path)
    return 0


def _cmd_run(args):
    from ftlm_io.atomic import check_target, same_file
    from ftlm_cosim.master import parse_override, simulate

    check_numbers(stop_time=args.stop_time, step_size=args.step_size)   # the span and size: once the SSP is open
    overrides = {}
    for text in args.overrides:
        name, value = parse_override(text)
        if name in overrides:
            raise FtlmError(f"--set {name} is given twice ({overrides[name]!r} and {value!r})")
        overrides[name] = value
    output = args.output or args.ssp.with_suffix(".csv")
    # every file this command reads; nothing is written onto one of them
    inputs = [args.ssp]
    if args.parameters is not None and Path(args.parameters).is_file():
        inputs.append(Path(args.parameters))
    ssp_path, temporary = args.ssp, None
    if args.replace is None:
        if args.mapping or args.save or args.strict:
            raise FtlmError("--map, --save and --strict need --replace COMPONENT=PATH.fmu")
    else:
        from ssp.replace import parse_mapping, parse_replace, replace_component

        component, fmu = parse_replace(args.replace)
        inputs.append(fmu)
        if args.save is not None:
            check_target(args.save, inputs, "saved SSP (--save)")
            if same_file(args.save, output):
                raise FtlmError(f"--save {args.save} and the result CSV {output} are the same file")
    check_target(output, inputs + ([args.save] if args.save is not None else []), "result CSV")
    if args.replace is not None:
        ssp_path = replace_component(args.ssp, component, fmu, parse_mapping(args.mapping), args.save,
                                     strict=args.strict,
                                     warn=lambda message: print(f"ftlm: warning: {message}", file=sys.stderr))
        temporary = None if args.save else ssp_path
    try:
        result = simulate(ssp_path, stop_time=args.stop_time, step_size=args.step_size,
                          parameter_set=args.parameters, overrides=overrides, output=output,
                          signals=args.signals, progress=not args.quiet, coupling=args.coupling, force=args.force)
    finally:
        if temporary is not None:
            Path(temporary).unlink(missing_ok=True)
    if not args.quiet:
        print(result)
    return 0


def _cmd_info(args):
    from ssp.package import SSPPackage
    from ssp.variants import variant_names

    with SSPPackage(args.ssp) as pkg:
        print(f"SSP {args.ssp}: system {pkg.system_name}")
        print(f"default experiment: start {pkg.start_time:g} s, stop "
              f"{'-' if pkg.stop_time is None else format(pkg.stop_time, 'g')} s, step size "
              f"{'-' if pkg.step_size is None else format(pkg.step_size, 'g')} s"
              f"{' (' + pkg.step_size_source + ')' if pkg.step_size_source else ''}")
        print("components:")
        for comp in pkg.components.values():
            print(f"  {comp.name}: {comp.source}")
            for k in comp.connectors.values():
                print(f"    {k.kind:<10} {k.type or '?':<8} {k.unit or '':<8} {k.name}")
        print("connections:")
        for c in pkg.connections:
            tr = f"  (factor {c.factor:g}, offset {c.offset:g})" if (c.factor, c.offset) != (1.0, 0.0) else ""
            if c.units:   # converted between the connectors' units (then any LinearTransformation)
                tr = f"  ({c.units}: factor {c.factor!r}, offset {c.offset!r})"
            print(f"  {c}{tr}")
        variants = set(variant_names(args.ssp))
        print("parameter sets:")
        for name, path in pkg.available_sets.items():
            bound = " (bound by the SSD: default)" if name in pkg.default_sets else ""
            variant = f", variant {name}.ssd" if name in variants else ""
            print(f"  {name}: {path.relative_to(pkg.root).as_posix()}{variant}{bound}")
        print(f"bound parameter values: {len(pkg.parameter_values)}")
    return 0


def _cmd_ssp(args):
    from .interop import select_set

    for line in select_set(args.ssp, args.name, args.output):
        print(line)
    return 0


def _cmd_compare(args):
    check_numbers(stop_time=args.stop_time, step_size=args.step_size)   # before any build or run
    return compare.run(args) or 0


def _cmd_bench(args):
    from . import bench

    return bench.run(args) or 0


def _cmd_study(args):
    from .studies import interop_matrix, robustness

    return (interop_matrix.run(args) if args.study == "interop" else robustness.run(args)) or 0


def _cmd_sweep(args):
    from . import sweep_cli

    return sweep_cli.run(args) or 0


def _cmd_host_env(args):
    from . import host_env

    return host_env.run(args)


def _stdout_is_gone() -> bool:
    """Whether our standard output is a pipe whose reader has gone away (the kernel reports
    POLLERR on its write end); if so, further output goes nowhere (the interpreter's last
    flush would otherwise print a traceback of its own)."""
    import select

    try:
        fd = sys.stdout.fileno()
        poll = select.poll()
        poll.register(fd, select.POLLOUT)
        if not any(events & select.POLLERR for _, events in poll.poll(0)):
            return False
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)
        return True
    except (OSError, ValueError, AttributeError):
        return False


def main(argv=None) -> int:
    from ftlm_io.signals import Terminated, terminate_as_interrupt

    parser = build_parser()
    args = parser.parse_args(argv)
    with contextlib.suppress(AttributeError, ValueError):   # a path that is not UTF-8 is printed as its bytes
        sys.stdout.reconfigure(errors="surrogateescape")
    handler = {"build": _cmd_build, "run": _cmd_run, "info": _cmd_info, "compare": _cmd_compare, "sweep": _cmd_sweep,
               "study": _cmd_study, "bench": _cmd_bench, "host-env": _cmd_host_env, "ssp": _cmd_ssp}[args.command]
    if threading.current_thread() is threading.main_thread():
        terminate_as_interrupt()   # SIGTERM cleans up like Ctrl-C (ftlm_io.signals)
    try:
        return int(handler(args) or 0)
    except BrokenPipeError:
        if not _stdout_is_gone():
            raise
        return 128 + signal.SIGPIPE   # quiet, as a Unix tool killed by SIGPIPE (`ftlm info X | head`)
    except KeyboardInterrupt as e:
        if args.debug:
            raise
        terminated = isinstance(e, Terminated)
        print(f"ftlm: error: {'terminated (SIGTERM)' if terminated else 'interrupted'}", file=sys.stderr)
        code = 143 if terminated else 130
        if getattr(e, "abandoned", False):
            # the master gave up a thread that is inside an FMU call (everything is cleaned up):
            # it can never be joined, and interpreter shutdown must not run beside it
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
        return code
    except (FtlmError, OSError, ValueError) as e:
        if args.debug:
            traceback.print_exc()
        msg = " ".join(str(e).split()) or type(e).__name__
        print(f"ftlm: error: {msg}", file=sys.stderr)
        return 1
    except Exception as e:   # a bug of ours: still one line (with --debug, the traceback)
        if args.debug:
            raise
        msg = " ".join(f"{type(e).__name__}: {e}".split())
        print(f"ftlm: error: internal error: {msg} (run with --debug for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
