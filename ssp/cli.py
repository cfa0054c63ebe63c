"""The ``ftlm`` command: build, run, info, compare."""

from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

from ftlm_analysis import compare

from .errors import FtlmError

__all__ = ["main", "build_parser"]


def _positive_float(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ftlm", description="FTLM co-simulation: build and run SSP packages")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="build the FMUs and the SSP packages FTLM.ssp and FTLM_PSF.ssp")
    b.add_argument("--output-dir", default="build", type=Path)

    r = sub.add_parser("run", help="simulate an SSP package")
    r.add_argument("ssp", type=Path)
    r.add_argument("--parameters", metavar="NAME|FILE.ssv",
                   help="parameter set shipped in the SSP (e.g. paper-experiment) or a .ssv file")
    r.add_argument("--stop-time", type=_positive_float)
    r.add_argument("--step-size", type=_positive_float)
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="component.variable=value")
    r.add_argument("--output", type=Path, help="CSV result file (default: <ssp stem>.csv)")
    r.add_argument("--signals", nargs="+", metavar="component.connector")
    r.add_argument("--quiet", action="store_true")

    i = sub.add_parser("info", help="describe an SSP package")
    i.add_argument("ssp", type=Path)

    c = sub.add_parser("compare", help="the main job: run both controllers, write metrics and figures")
    compare.add_arguments(c)
    return p


def _cmd_build(args):
    from .build import build_all

    for path in build_all(Path(args.output_dir)).values():
        print(path)
    return 0


def _cmd_run(args):
    from .master import parse_override, simulate

    overrides = dict(parse_override(s) for s in args.overrides)
    output = args.output or args.ssp.with_suffix(".csv")
    result = simulate(args.ssp, stop_time=args.stop_time, step_size=args.step_size,
                      parameter_set=args.parameters, overrides=overrides, output=output,
                      signals=args.signals, progress=not args.quiet)
    if not args.quiet:
        print(result)
    return 0


def _cmd_info(args):
    from .package import SSPPackage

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
            print(f"  {c}{tr}")
        print("parameter sets:")
        for name, path in pkg.available_sets.items():
            bound = " (bound by the SSD: default)" if name in pkg.bound_sets else ""
            print(f"  {name}: {path.relative_to(pkg.root).as_posix()}{bound}")
        print(f"bound parameter values: {len(pkg.parameter_values)}")
    return 0


def _cmd_compare(args):
    return compare.run(args) or 0


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = {"build": _cmd_build, "run": _cmd_run, "info": _cmd_info, "compare": _cmd_compare}[args.command]
    try:
        return int(handler(args) or 0)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("ftlm: error: interrupted", file=sys.stderr)
        return 130
    except (FtlmError, OSError, ValueError) as e:
        if args.debug:
            traceback.print_exc()
        msg = " ".join(str(e).split()) or type(e).__name__
        print(f"ftlm: error: {msg}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
