"""How many local worker processes a batch starts: never more than the cores this process
may run on, since more only share those cores and each worker costs a Python interpreter
with numpy and the FMUs loaded (``ftlm sweep``, ``ftlm study robustness`` and
``python -m ftlm.studies.generalisation run`` all size their pools here)."""
from __future__ import annotations

import os
import sys


def usable_cores() -> int:
    """The cores this process may run on: its CPU affinity where the system has one (a
    container or ``taskset`` limits it below ``os.cpu_count()``), else ``os.cpu_count()``."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not Linux (macOS, Windows have no sched_getaffinity)
        return max(1, os.cpu_count() or 1)


def cap_workers(requested: int | None) -> int:
    """``requested`` local workers (None: one per usable core), at most the usable cores.

    Capping is said in one line on stderr (nothing is changed silently); a request at or
    below the cores is returned as it is."""
    cores = usable_cores()
    if requested is None:
        return cores
    if requested > cores:
        sys.stderr.write(f"ftlm: --workers {requested} is more than the {cores} core(s) this process "
                         f"may use: capped at {cores}\n")
        return cores
    return requested
