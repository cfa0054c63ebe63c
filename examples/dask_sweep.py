"""A sweep from Python on a Dask cluster (here a LocalCluster of 2 processes; pass a scheduler
address to Client for a real one): a grid over link 2's stiffness, one result row per run.

    python examples/dask_sweep.py [OUTPUT_FOLDER]
"""
import logging
import sys
from pathlib import Path

from distributed import Client, LocalCluster

from ftlm_batch.spec import parse_spec
from ftlm_batch.sweep import run_sweep

from _build import build_dir



def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/example-dask-sweep")
    spec = parse_spec({
        "ssp": str(build_dir() / "FTLM_native.ssp"),
        "parameter_set": "robust-simulation",
        "stop_time": 2.0,
        "grid": {"plant.Ks2": [2.0, 2.5, 3.0]},
        "output": {"path": str(out)},
    }, source="examples/dask_sweep.py")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        report = run_sweep(spec, scheduler=client, quiet=True)
    print(report)
    for row in sorted(report.rows, key=lambda r: r["plant.Ks2"]):
        print(f"Ks2 {row['plant.Ks2']:.1f}: {row['status']}, max |alpha2| {row['vibration_max_deg_2']:.4f} deg")


if __name__ == "__main__":   # Dask's worker processes import this file: nothing runs at import
    main()
