"""Throughput of ``ftlm sweep``: runs of 20 s per minute with 1 and with 2 local workers.

    .venv/bin/python bench/bench_sweep.py [--runs 600] [--stop-time 20] [--wait-idle 300]
        [--ssp build/FTLM_native.ssp build/FTLM_PSF_native.ssp] [--workers 1 2] [--repeat 1]

The same sweep (a grid of plant.Ks2 values on every SSP given, ``--runs`` runs in all,
paper-simulation, 1 ms steps, ``--stop-time`` simulated each) runs once per worker count
into a fresh temporary folder (no resume). Wall time covers everything ``run_sweep``
does: worker start-up (spawn, import, FMU instantiation), the runs, the result files and
the summary. The default 600 runs: with the compiled stepping loop a native run takes ~0.05 s in
the worker, so 120 runs (the earlier default) were ~6 s of runs beside ~2 s fixed per sweep
(start-up, names check, runs.parquet, summary.md, the box plots), and their ratio measured that
fixed part more than the throughput. Before and after each measurement the 1-minute load average and the busiest
other processes are printed, so a loaded machine shows in the report; ``--wait-idle S``
waits, before each measurement, up to S seconds for the CPUs to be less than 15 % busy (and
says whether they were). With ``--repeat``, the worker counts are interleaved (1, 2, 1, 2).
The targets (>= 300 runs of 20 s per minute on 2 workers, 2 workers >= 1.8x
one) are printed with the measured values at the end.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ftlm_batch.sweep import run_sweep  # noqa: E402
from ftlm_batch.spec import parse_spec  # noqa: E402

TARGET_RUNS_PER_MIN = 300.0
TARGET_SPEEDUP = 1.8


def others(n=3) -> str:
    """The busiest processes that are not this benchmark (ps, %CPU over their lifetime)."""
    try:
        out = subprocess.run(["ps", "-eo", "pid,ppid,pcpu,etimes,comm", "--sort=-pcpu"], capture_output=True,
                             text=True, timeout=5).stdout.splitlines()[1:]
    except Exception:
        return "?"
    me = os.getpid()
    rows = [line.split() for line in out]
    rows = [r for r in rows if len(r) >= 5 and int(r[0]) != me and int(r[1]) != me and r[4] != "ps"]
    return ", ".join(f"{r[4]}({r[0]}) {r[2]}%" for r in rows[:n])


def cpu_busy_fraction(seconds=1.0) -> float:
    def read():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]
    t0, i0 = read()
    time.sleep(seconds)
    t1, i1 = read()
    return 1.0 - (i1 - i0) / max(1, t1 - t0)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=600, help="runs in all (split over the SSPs)")
    p.add_argument("--stop-time", type=float, default=20.0)
    p.add_argument("--ssp", nargs="+", default=["build/FTLM_native.ssp", "build/FTLM_PSF_native.ssp"])
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--wait-idle", type=float, default=0.0,
                   help="wait up to this many seconds for the CPUs to be < 15 %% busy before measuring")
    p.add_argument("--repeat", type=int, default=1, help="measure each worker count this many times (best kept)")
    args = p.parse_args(argv)
    missing = [s for s in args.ssp if not Path(s).is_file()]
    if missing:
        print(f"bench_sweep: not built: {', '.join(missing)} (ftlm build writes build/*.ssp)", file=sys.stderr)
        return 1
    if args.runs % len(args.ssp):
        p.error(f"--runs {args.runs} is not a multiple of the {len(args.ssp)} SSPs")
    def wait_idle():
        """Wait up to --wait-idle s for the CPUs to be < 15 % busy; the busy fraction at the end."""
        deadline = time.monotonic() + args.wait_idle
        busy = cpu_busy_fraction(2.0)
        while time.monotonic() < deadline and busy > 0.15:
            busy = cpu_busy_fraction(2.0)
        return busy

    per_ssp = args.runs // len(args.ssp)
    grid = [round(2.0 + 1.0 * i / per_ssp, 6) for i in range(per_ssp)]
    print(f"# bench_sweep: {args.runs} runs x {args.stop_time:g} s simulated (h = 1 ms), {', '.join(args.ssp)}, "
          f"{os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"idle check before: CPU busy {100 * cpu_busy_fraction():.0f} % over 1 s, load "
          f"{os.getloadavg()[0]:.2f}; busiest: {others()}")
    results, steadies, loads = {}, {}, {}
    for w in [w for _ in range(args.repeat) for w in args.workers]:   # interleaved: 1, 2, 1, 2, ...
        if args.wait_idle:
            busy = wait_idle()
            print(f"before workers {w}: CPU busy {100 * busy:.0f} % "
                  f"({'idle' if busy <= 0.15 else f'NOT idle after waiting {args.wait_idle:g} s: a shared machine'})")
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
            spec = parse_spec({"ssp": list(args.ssp), "parameter_set": "paper-simulation",
                               "stop_time": args.stop_time, "step_size": 1e-3, "grid": {"plant.Ks2": grid},
                               "output": {"path": tmp}}, "bench")
            load0 = os.getloadavg()[0]
            t0 = time.perf_counter()
            report = run_sweep(spec, workers=w, quiet=True)
            wall = time.perf_counter() - t0
            load1 = os.getloadavg()[0]
            per_run = [r["wall_time_s"] for r in report.rows]
            assert report.counts["ok"] == args.runs, report.counts
            rate = args.runs / wall * 60
            steady = args.runs / (wall - report.startup) * 60
            if rate > results.get(w, 0.0):
                results[w], loads[w] = rate, (load0, load1)
            steadies[w] = max(steadies.get(w, 0.0), steady)
            print(f"workers {w}: {wall:.1f} s wall ({report.startup:.1f} s worker start-up), {rate:.1f} runs/min "
                  f"end to end, {steady:.1f} runs/min after start-up; per run in the worker "
                  f"{min(per_run):.2f}..{max(per_run):.2f} s (mean {sum(per_run) / len(per_run):.2f} s); "
                  f"load {load0:.2f} -> {load1:.2f}; busiest: {others()}")
    if 1 in results and 2 in results:
        print(f"speed-up 2 vs 1 workers: {results[2] / results[1]:.2f}x end to end, "
              f"{steadies[2] / steadies[1]:.2f}x after start-up")
    print("targets:")
    if 2 in results:
        r = results[2]
        print(f"  2 workers >= {TARGET_RUNS_PER_MIN:g} runs of {args.stop_time:g} s per minute: {r:.1f} "
              f"({'holds' if r >= TARGET_RUNS_PER_MIN else 'does NOT hold'}; load {loads[2][0]:.2f} -> {loads[2][1]:.2f})")
    if 1 in results and 2 in results:
        s = results[2] / results[1]
        print(f"  2 workers >= {TARGET_SPEEDUP:g}x one (end to end): {s:.2f}x "
              f"({'holds' if s >= TARGET_SPEEDUP else 'does NOT hold'}; load {loads[1][0]:.2f} -> {loads[1][1]:.2f} "
              f"and {loads[2][0]:.2f} -> {loads[2][1]:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
