"""Throughput of ``ftlm sweep`` against its limit: runs of 20 s per minute on 1 and 2 local workers.

    .venv/bin/python bench/bench_sweep.py [--runs 600] [--pairs 3] [--fit-runs 50 200 800]
        [--stop-time 20] [--ssp build/FTLM_native.ssp build/FTLM_PSF_native.ssp] [--wait-idle 0]

Every sweep is a grid of plant.Ks2 values on every SSP given (the same number of runs on
each), paper-simulation, 1 ms steps, ``--stop-time`` simulated per run, into a fresh
temporary folder (no resume). Its wall time covers everything ``run_sweep`` does: worker
start-up (spawn, imports, FMU instantiation), the runs, ``runs.csv``/``runs.parquet``, the
summary and the box plots. It measures, in this order:

* **the cost of a run** in this process, per SSP, median of ``--cost-repeats`` runs: the run
  in memory as a worker does it (``Simulation.run``, output=None, the signals the metrics
  need: the FMUs, the compiled loop, fmi2Reset and initialization), and the whole of a
  worker's run (``execute``: that run plus the metrics). Measured again before each pair,
  so each pair is set against the cost at its own time (the machine may be shared).
  **The limit** on W workers is W x 60 s divided by the mean cost over the sweep's runs of
  the run in memory; the worker's own ceiling is the same with ``execute``'s cost.
* **``--pairs`` interleaved pairs** of ``--runs`` runs on 1 then 2 workers (1, 2, 1, 2, ...):
  runs per minute end to end and after the worker start-up, each pair's speed-up, the
  fraction of the limit;
* **the fixed cost per sweep**: sweeps of each ``--fit-runs`` count on ``--fit-workers``
  workers, and a least-squares line wall = fixed + n x per-run through them: ``fixed`` is
  what a sweep costs besides its runs, ``per-run`` gives the steady rate (60 / per-run runs
  per minute, set against the limit), and each count's share of fixed cost is listed.

Before and after each sweep the 1-minute load average and the busiest other processes
are printed, so a loaded machine shows in the report; ``--wait-idle S`` waits, before each
measurement, up to S seconds for the CPUs to be less than 15 % busy (and says whether they
were). The targets are printed with the measured values at the end: 2 workers >= 90 % of
the limit (every pair), 2 workers >= 1.85x one (every pair), >= 300 runs per minute on 2.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ftlm_batch import sweep as sweep_module  # noqa: E402
from ftlm_batch.spec import parse_spec  # noqa: E402

TARGET_RUNS_PER_MIN = 300.0
TARGET_FRACTION_OF_LIMIT = 0.90
TARGET_SPEEDUP = 1.85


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


def load() -> float:
    return os.getloadavg()[0]


def least_squares(xs, ys):
    """(intercept, slope) of the least-squares line through (xs, ys)."""
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return my - slope * mx, slope


class Bench:
    def __init__(self, args):
        self.args = args
        self.first_ks2 = 2.0

    def task(self, ssp: str) -> dict:
        """A run as the sweep hands it to a worker (ftlm_batch.sweep._run)."""
        return {"run_id": "cost", "ssp_key": Path(ssp).name, "stop_time": self.args.stop_time, "step_size": 1e-3,
                "parameter_set": "paper-simulation", "coupling": None, "overrides": {"plant.Ks2": self.first_ks2},
                "k_b": [None, None], "band_deg": 0.5}

    def costs(self) -> dict:
        """Per SSP: (median s of the run in memory, median s of a worker's whole run)."""
        out = {}
        for ssp in self.args.ssp:
            task = self.task(ssp)
            sim = sweep_module._simulation(task["ssp_key"], ssp)   # the worker's own cache, in this process
            run, whole = [], []
            for i in range(self.args.cost_repeats + 1):
                t0 = time.perf_counter()
                sim.run(stop_time=task["stop_time"], step_size=task["step_size"], parameter_set=task["parameter_set"],
                        overrides=task["overrides"], output=None)
                t1 = time.perf_counter()
                row = sweep_module.execute(task, ssp)
                t2 = time.perf_counter()
                assert row["status"] == "ok", row["error"]
                if i:   # the first of each is a warm-up
                    run.append(t1 - t0)
                    whole.append(t2 - t1)
            out[ssp] = (statistics.median(run), statistics.median(whole))
        return out

    def print_costs(self, costs, when):
        parts = [f"{Path(s).name} {c[0] * 1e3:.1f} ms in memory, {c[1] * 1e3:.1f} ms whole" for s, c in costs.items()]
        run = statistics.fmean(c[0] for c in costs.values())
        whole = statistics.fmean(c[1] for c in costs.values())
        print(f"cost per run ({when}, median of {self.args.cost_repeats}, load {load():.2f}): {'; '.join(parts)}; "
              f"mean over the sweep's runs {run * 1e3:.1f} ms in memory (limit {60 / run:.0f} runs/min per "
              f"worker), {whole * 1e3:.1f} ms whole (worker ceiling {60 / whole:.0f} runs/min per worker)")
        return run, whole

    def wait_idle(self):
        """Wait up to --wait-idle s for the CPUs to be < 15 % busy; say whether they were."""
        if not self.args.wait_idle:
            return
        deadline = time.monotonic() + self.args.wait_idle
        busy = cpu_busy_fraction(2.0)
        while time.monotonic() < deadline and busy > 0.15:
            busy = cpu_busy_fraction(2.0)
        print(f"  CPU busy {100 * busy:.0f} % "
              f"({'idle' if busy <= 0.15 else f'NOT idle after waiting {self.args.wait_idle:g} s: a shared machine'})")

    def sweep(self, runs: int, workers: int) -> dict:
        per_ssp = runs // len(self.args.ssp)
        grid = [round(self.first_ks2 + 1.0 * i / per_ssp, 6) for i in range(per_ssp)]
        self.wait_idle()
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
            spec = parse_spec({"ssp": list(self.args.ssp), "parameter_set": "paper-simulation",
                               "stop_time": self.args.stop_time, "step_size": 1e-3, "grid": {"plant.Ks2": grid},
                               "output": {"path": tmp}}, "bench")
            load0 = load()
            t0 = time.perf_counter()
            report = sweep_module.run_sweep(spec, workers=workers, quiet=True)
            wall = time.perf_counter() - t0
            load1 = load()
        assert report.counts["ok"] == runs, report.counts
        per_run = [r["wall_time_s"] for r in report.rows]
        m = {"runs": runs, "workers": workers, "wall": wall, "startup": report.startup,
             "rate": runs / wall * 60, "steady": runs / (wall - report.startup) * 60,
             "per_run_mean": statistics.fmean(per_run), "load": (load0, load1)}
        print(f"  {runs} runs on {workers} worker(s): {wall:.2f} s wall ({report.startup:.2f} s worker start-up), "
              f"{m['rate']:.1f} runs/min end to end, {m['steady']:.1f} after start-up; per run in the worker "
              f"{min(per_run):.3f}..{max(per_run):.3f} s (mean {m['per_run_mean']:.3f} s); "
              f"load {load0:.2f} -> {load1:.2f}; busiest: {others()}")
        return m


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=600, help="runs per sweep of each pair (split over the SSPs)")
    p.add_argument("--pairs", type=int, default=3, help="interleaved pairs (1 then 2 workers; 0: the fit only)")
    p.add_argument("--fit-runs", type=int, nargs="*", default=[50, 200, 800],
                   help="run counts of the fixed-cost fit (none: no fit)")
    p.add_argument("--fit-workers", type=int, default=2)
    p.add_argument("--cost-repeats", type=int, default=5, help="runs per SSP of each cost measurement")
    p.add_argument("--stop-time", type=float, default=20.0)
    p.add_argument("--ssp", nargs="+", default=["build/FTLM_native.ssp", "build/FTLM_PSF_native.ssp"])
    p.add_argument("--wait-idle", type=float, default=0.0,
                   help="wait up to this many seconds for the CPUs to be < 15 %% busy before each measurement")
    args = p.parse_args(argv)
    missing = [s for s in args.ssp if not Path(s).is_file()]
    if missing:
        print(f"bench_sweep: not built: {', '.join(missing)} (ftlm build writes build/*.ssp)", file=sys.stderr)
        return 1
    for n in [args.runs, *args.fit_runs]:
        if n <= 0 or n % len(args.ssp):
            p.error(f"{n} runs: not a positive multiple of the {len(args.ssp)} SSPs")
    if args.fit_runs and len(set(args.fit_runs)) < 2:
        p.error("--fit-runs: at least two different run counts for a line")
    if args.pairs < 0 or args.cost_repeats < 1 or not (args.pairs or args.fit_runs):
        p.error("--pairs >= 0 and --cost-repeats >= 1, and pairs or a fit to measure")

    bench = Bench(args)
    print(f"# bench_sweep: {time.strftime('%Y-%m-%d %H:%M:%S %Z')}; {args.pairs} pairs of {args.runs} runs x "
          f"{args.stop_time:g} s simulated (h = 1 ms), fit over {args.fit_runs} runs on {args.fit_workers} workers; "
          f"{', '.join(args.ssp)}; {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"before: CPU busy {100 * cpu_busy_fraction():.0f} % over 1 s, load {load():.2f}; busiest: {others()}")
    pairs = []
    for k in range(args.pairs):
        print(f"pair {k + 1}:")
        cost, whole = bench.print_costs(bench.costs(), f"before pair {k + 1}")
        one, two = bench.sweep(args.runs, 1), bench.sweep(args.runs, 2)
        pairs.append({"cost": cost, "whole": whole, 1: one, 2: two})
        print(f"  speed-up {two['rate'] / one['rate']:.2f}x end to end ({two['steady'] / one['steady']:.2f}x after "
              f"start-up); 2 workers at {two['rate'] / (2 * 60 / cost):.1%} of the limit "
              f"({2 * 60 / cost:.0f} runs/min), 1 worker at {one['rate'] / (60 / cost):.1%} ({60 / cost:.0f})")

    fit = None
    if args.fit_runs:
        print(f"fixed cost per sweep ({args.fit_workers} workers):")
        cost, whole = bench.print_costs(bench.costs(), "before the fit")
        points = [bench.sweep(n, args.fit_workers) for n in args.fit_runs]
        fixed, per_run = least_squares([m["runs"] for m in points], [m["wall"] for m in points])
        limit = args.fit_workers * 60 / cost
        fit = {"fixed": fixed, "per_run": per_run, "limit": limit}
        print(f"  wall = {fixed:.2f} s + n x {per_run * 1e3:.2f} ms: fixed cost {fixed:.2f} s per sweep; steady "
              f"{60 / per_run:.0f} runs/min = {60 / per_run / limit:.1%} of the limit ({limit:.0f} runs/min)")
        for m in points:
            print(f"  {m['runs']:5d} runs: {m['wall']:.2f} s wall, {m['rate']:.1f} runs/min end to end "
                  f"({m['rate'] / limit:.1%} of the limit), fixed cost {fixed / m['wall']:.0%} of the wall")

    if not pairs:
        print(f"after: load {load():.2f}")
        return 0
    print("summary (runs/min end to end; the limit from the cost measured before each pair):")
    print("| pair | 1 worker | 2 workers | speed-up | limit on 2 | 2 workers / limit | load 1 -> 2 |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for k, pr in enumerate(pairs):
        limit2 = 2 * 60 / pr["cost"]
        print(f"| {k + 1} | {pr[1]['rate']:.0f} | {pr[2]['rate']:.0f} | {pr[2]['rate'] / pr[1]['rate']:.2f}x | "
              f"{limit2:.0f} | {pr[2]['rate'] / limit2:.1%} | {pr[1]['load'][0]:.2f} -> {pr[2]['load'][1]:.2f} |")
    print("targets:")
    fractions = [pr[2]["rate"] / (2 * 60 / pr["cost"]) for pr in pairs]
    speedups = [pr[2]["rate"] / pr[1]["rate"] for pr in pairs]
    rates = [pr[2]["rate"] for pr in pairs]

    def verdict(ok):
        return "holds" if ok else "does NOT hold"

    print(f"  2 workers >= {TARGET_FRACTION_OF_LIMIT:.0%} of the limit, every pair: "
          f"{', '.join(f'{f:.1%}' for f in fractions)} ({verdict(min(fractions) >= TARGET_FRACTION_OF_LIMIT)})")
    print(f"  2 workers >= {TARGET_SPEEDUP:g}x one, every pair: {', '.join(f'{s:.2f}x' for s in speedups)} "
          f"({verdict(min(speedups) >= TARGET_SPEEDUP)})")
    print(f"  2 workers >= {TARGET_RUNS_PER_MIN:g} runs of {args.stop_time:g} s per minute: "
          f"{', '.join(f'{r:.0f}' for r in rates)} ({verdict(min(rates) >= TARGET_RUNS_PER_MIN)})")
    if fit is not None:
        print(f"  (fit: {fit['fixed']:.2f} s fixed per sweep; steady {60 / fit['per_run']:.0f} runs/min on "
              f"{args.fit_workers} workers, {60 / fit['per_run'] / fit['limit']:.1%} of the limit)")
    print(f"after: load {load():.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
