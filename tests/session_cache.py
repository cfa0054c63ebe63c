"""Work done once per test session for every pytest-xdist worker (test helper).

Under ``pytest -n`` each worker is its own process with its own session fixtures: a session
fixture that builds the FMUs would build them once per worker. ``shared(...)`` runs the work
once, in the session's own temporary folder, under a file lock: the first worker to need it
does it, a worker that needs it meanwhile waits for it, and later ones read what it recorded.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
from pathlib import Path


def session_folder(tmp_path_factory) -> Path:
    """The folder of this test session that every worker shares (it is made fresh for each run)."""
    base = tmp_path_factory.getbasetemp()
    # a worker's basetemp is <session's basetemp>/<worker id> (xdist's workermanage)
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def shared(tmp_path_factory, name: str, make):
    """``make(folder)`` run once per session, into ``<session>/shared/<name>``; its result (JSON:
    str, numbers, lists, dicts) returned to every caller of any worker. A ``make`` that raises
    records nothing: the next caller does the work again (and fails the same way)."""
    root = session_folder(tmp_path_factory) / "shared"
    root.mkdir(exist_ok=True)
    folder, record = root / name, root / f"{name}.json"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)   # released when the file is closed, also if make raises
        if record.exists():
            return json.loads(record.read_text())
        if folder.exists():   # what a failed attempt left
            shutil.rmtree(folder)
        folder.mkdir()
        result = make(folder)
        partial = record.with_suffix(".partial")
        partial.write_text(json.dumps(result))
        partial.replace(record)
        return result


def shared_paths(tmp_path_factory, name: str, make) -> dict[str, Path]:
    """``shared`` for a ``make`` that returns name -> path."""
    return {key: Path(p) for key, p in shared(tmp_path_factory, name,
                                              lambda folder: {k: str(v) for k, v in make(folder).items()}).items()}
