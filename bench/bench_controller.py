"""Median / p99 of compute + advance per communication step (time.perf_counter_ns).

Run:  .venv/bin/python bench/bench_controller.py [--samples 20000]
Inputs: a closed loop on a double-integrator pair (m = 0.23, 0.0094 kg m^2, +-1 N.m
deadzone) tracking the default square references at dt = 1 ms, so S, S_tau and the
weights take realistic values; only the controller calls are timed.
"fixed-time ... (FMU path)" times what the FMU slave calls per step instead, in both
discretisations (ftlm_controller.sampled): explicit (the law as written at the sample, no delay):
compute_flat (ten scalars in, torque tuple out) + diagnostic_values() (18 floats) + advance;
implicit with the one-sample computation delay (the FMUs' default): compute (records the inputs)
+ advance (the law at the predicted state, then its adaptation) + diagnostic_values().
The load average is printed before and after: on a shared machine compare runs at like loads.
"""
import argparse
import platform
import time

import numpy as np

from ftlm_controller import FixedTimeController, PSFController, ReferenceGenerator, SampledData
from ftlm_controller.variants import make_fixed_time


def run(ctrl, n, dt=1e-3, masses=(0.23, 0.0094), fmu_path=False, delayed=False):
    ref = ReferenceGenerator()
    m = np.asarray(masses)
    q = np.zeros(2); v = np.zeros(2)
    times = np.empty(n, dtype=np.int64)
    for k in range(n):
        p, pv, pa = ref.evaluate_scalars(k * dt)
        qs, vs = q.tolist(), v.tolist()
        if delayed:
            t0 = time.perf_counter_ns()
            ctrl.compute(qs, vs, p, pv, pa)
            ctrl.advance(dt)
            tau = ctrl.applied
            ctrl.diagnostic_values()
            times[k] = time.perf_counter_ns() - t0
            tau = np.array(tau)
        elif fmu_path:
            t0 = time.perf_counter_ns()
            tau = ctrl.compute_flat(qs[0], qs[1], vs[0], vs[1], p[0], p[1], pv[0], pv[1], pa[0], pa[1])
            ctrl.diagnostic_values()
            ctrl.advance(dt)
            times[k] = time.perf_counter_ns() - t0
            tau = np.array(tau)
        else:
            t0 = time.perf_counter_ns()
            tau = ctrl.compute(qs, vs, p, pv, pa)
            ctrl.advance(dt)
            times[k] = time.perf_counter_ns() - t0
        u = np.where(tau >= 1, tau - 1, np.where(tau <= -1, tau + 1, 0.0))
        a = u / m
        q = q + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
    return times


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=20000)
    args = ap.parse_args()
    with open("/proc/loadavg") as f:
        load = f.read().split()[0]
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, load {load}")
    for name, ctrl, fmu_path, delayed in (
            ("fixed-time, explicit", FixedTimeController(), False, False),
            ("fixed-time, explicit (FMU path)", FixedTimeController(), True, False),
            ("fixed-time, implicit + delay (FMU path)", make_fixed_time(sampling=SampledData()), True, True),
            ("PSF", PSFController(), False, False)):
        t = run(ctrl, args.samples, fmu_path=fmu_path, delayed=delayed) / 1000.0
        print(f"{name:40s} compute+advance over {args.samples} steps: median {np.median(t):6.1f} us, "
              f"p99 {np.percentile(t, 99):6.1f} us, max {t.max():7.1f} us")
    with open("/proc/loadavg") as f:
        print(f"load {f.read().split()[0]} after")


if __name__ == "__main__":
    main()
