"""Benchmark of one Plant.step at dt = 1 ms (default parameters).

Usage:  .venv/bin/python bench/bench_plant.py [--steps N] [--substeps K]

Prints the median and 99th percentile of the wall time of one step
(time.perf_counter_ns around each call) and the resulting capacity in
steps per second and simulated seconds per wall second.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time

from ftlm_plant import Plant, PlantParameters


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--substeps", type=int,
                        default=PlantParameters().substeps)
    parser.add_argument("--dt", type=float, default=1e-3)
    args = parser.parse_args(argv)

    plant = Plant(PlantParameters(substeps=args.substeps))
    dt = args.dt
    # torque commands outside the deadzone so the actuator path is active
    commands = [(6.0 * math.sin(3.0 * k * dt) + 1.5,
                 2.0 * math.cos(7.0 * k * dt)) for k in range(args.steps)]
    for tau1, tau2 in commands[:1000]:          # warm-up
        plant.step(tau1, tau2, dt)
    plant.reset()
    samples = [0] * args.steps
    clock = time.perf_counter_ns
    step = plant.step
    for k, (tau1, tau2) in enumerate(commands):
        t0 = clock()
        step(tau1, tau2, dt)
        samples[k] = clock() - t0
    samples.sort()
    median_us = statistics.median(samples) / 1e3
    p99_us = samples[int(0.99 * (len(samples) - 1))] / 1e3
    print(f"python {platform.python_version()} on {platform.machine()}, "
          f"{args.steps} steps, dt = {dt * 1e3:g} ms, "
          f"substeps = {args.substeps}")
    print(f"Plant.step median {median_us:.2f} us, p99 {p99_us:.2f} us")
    print(f"capacity at the median: {1e6 / median_us:,.0f} steps/s "
          f"= {1e6 / median_us * dt:,.1f} simulated s per wall s "
          f"at dt = {dt * 1e3:g} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
