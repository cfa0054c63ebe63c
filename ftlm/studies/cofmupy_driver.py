"""Run one CoFmuPy configuration and print the cell's result as one JSON line.

Run by ``interop_matrix`` in CoFmuPy's own Python (CoFmuPy 1.0.0 pins fmpy, pythonfmu and
pythonfmu3 versions that conflict with ours, so it cannot share the project's venv): it imports
only the standard library and cofmupy, nothing of ours.

    python cofmupy_driver.py '{"config": "config.json", "stop": 20.0, "h": 0.001,
                               "state": ["plant.theta1", ...], "probes": ["controller.variant", ...]}'
"""
import contextlib
import io
import json
import os
import sys


def main(job):
    from cofmupy import Coordinator

    coordinator = Coordinator()
    with contextlib.redirect_stdout(io.StringIO()):   # CoFmuPy prints its progress
        coordinator.start(job["config"])

    def get(name):
        comp, _, var = name.partition(".")
        value = coordinator.get_variable((comp, var))
        return float(value[0] if isinstance(value, (list, tuple)) else value)

    n = round(job["stop"] / job["h"])
    t = 0.0
    for k in range(n):
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                coordinator.do_step(job["h"])
        except Exception as e:   # the step refused by an FMU: fmpy raises FMICallException
            return {"status": "fails", "time": k * job["h"], "error": " ".join(f"{type(e).__name__}: {e}".split())}
        t = coordinator.master.current_time
    return {"status": "completes", "time": t, "end": {s: get(s) for s in job["state"]},
            "probes": {p: get(p) for p in job["probes"]}}


if __name__ == "__main__":
    result = main(json.loads(sys.argv[1]))
    print(json.dumps(result), flush=True)
    os._exit(0)   # the result is out; the FMU libraries' exit handlers are not this cell's business
