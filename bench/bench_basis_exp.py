"""The basis's exponential: ieee_math's vectorised exp against the C library's exp per element.

Run:  .venv/bin/python bench/bench_basis_exp.py [--samples 5000] [--rounds 3]

Times, in one process and interleaved round by round (so that both see the same load),

* the fixed-time law's compute + advance per sample as the FMU slave calls it (compute_flat,
  diagnostic_values, advance; the closed loop of bench_controller.py), and
* the basis alone (GaussianRBFBank's bound evaluation: 2 layers, 64 exponentials),

once with the bank as it is (``ieee_math.bind_exp``: one vectorised call) and once with the
bank's exponential put back to what it was before (``halves[:] = list(map(math.exp, ...))``:
the C library's exp, element by element), all else equal. Prints the medians over the rounds
of the per-round medians, their ratio and the load average before and after: on a shared
machine the absolute times move with the load, the ratio much less.
"""
import argparse
import math
import platform
import time

import numpy as np

import ftlm_controller.rbf as rbf
from ftlm_controller import FixedTimeController, GaussianRBFBank

from bench_controller import run


def libm_bind_exp(x, out):
    """The bank's exponential before ieee_math: math.exp element by element."""
    exp = math.exp

    def evaluate():
        out[:] = list(map(exp, x.tolist()))
        return out
    return evaluate


def with_exp(binder, make):
    """``make()`` with GaussianRBFBank.bind using ``binder`` for its exponential."""
    saved = rbf.bind_exp
    rbf.bind_exp = binder
    try:
        return make()
    finally:
        rbf.bind_exp = saved


def basis_times(evaluate, n):
    clock = time.perf_counter_ns
    t = np.empty(n, dtype=np.int64)
    for k in range(n):
        a = clock()
        evaluate()
        t[k] = clock() - a
    return t / 1000.0


def load():
    with open("/proc/loadavg") as f:
        return f.read().split()[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, load {load()}")
    variants = {"ieee_math (vectorised)": rbf.bind_exp, "math.exp per element": libm_bind_exp}
    rng = np.random.default_rng(0)
    terms = rng.normal(size=9 * 4)
    law, basis = {v: [] for v in variants}, {v: [] for v in variants}
    for _ in range(args.rounds):
        for name, binder in variants.items():
            ctrl = with_exp(binder, FixedTimeController)
            law[name].append(np.median(run(ctrl, args.samples, fmu_path=True) / 1000.0))
            bank = GaussianRBFBank([4.0, 3.0])
            evaluate = with_exp(binder, lambda: bank.bind(np.empty((2, 1, 256)), terms))
            basis[name].append(np.median(basis_times(evaluate, args.samples)))
    new, old = variants
    for label, table in (("law compute+advance per sample (FMU path)", law), ("basis alone (64 exps)", basis)):
        med = {v: float(np.median(table[v])) for v in variants}
        print(f"{label}: " + ", ".join(f"{v} {med[v]:.1f} us" for v in variants)
              + f"; ratio {new} / {old} = {med[new] / med[old]:.2f}")
    print(f"load {load()} after")


if __name__ == "__main__":
    main()
