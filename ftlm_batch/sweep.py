"""Batch runs: ``ftlm sweep`` (parameter grids and Monte Carlo over SSPs).

* **Spec and runs**: :mod:`ftlm_batch.spec` (TOML, validation, seeded draws, run ids).
* **Workers**: :func:`execute` runs one run in a worker process with a
  worker-local cache of :class:`ftlm_cosim.master.Simulation` (one per SSP per worker
  thread: FMUs extracted and instantiated once, ``fmi2Reset`` between runs;
  rebuilt after a failed run so no state leaks into the next one).
* **Local** (default): ``--workers N`` worker processes (spawn), each fed through its own
  pipe and holding two runs: the one it runs and the next, queued, so it never waits for
  the sweep between runs. A run that exceeds ``--timeout`` (counted from when that run
  started) has its worker process killed (SIGKILL) and replaced; a worker that dies is
  reported with the run it was running; the run queued behind it, not started, goes back
  to the front of the queue (it runs once, on the next free worker). The other workers go on.
* **Dask** (``--scheduler ADDRESS``): ``dask.distributed.Client(address)``;
  the SSP bytes are broadcast to the workers (no shared file system needed),
  each Dask worker keeps its Simulations across tasks (same cache); a timed
  out task is cancelled and its worker restarted (``Client.restart_workers``).
* **Results**: ``<output>/runs.csv`` appended as runs finish (one row per run;
  never rewritten: a re-run appends a newer row, the last row of a run id
  counts), ``runs.parquet`` rewritten atomically from the rows at checkpoints
  and at the end (deduplicated, in spec order; with the parquet extra, else a
  line says it is not written), ``summary.md`` and
  ``boxplots.png`` at the end.  A run id already in ``runs.csv`` is skipped
  (``--retry-failed``: re-run failed/timeout ones). The folder is locked
  (ftlm_io.atomic): a second sweep into it fails at once naming this one.
* **Workers die with the sweep**: each local worker asks the kernel for SIGKILL
  when its parent dies (``prctl(PR_SET_PDEATHSIG)``), and extracts its SSPs
  into its own folder under one scratch folder of the sweep; the sweep removes
  a killed worker's folder, and a janitor process (started first, in its own
  session) removes the scratch folder when the sweep process ends, however it
  ends (even by SIGKILL).
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from pathlib import Path

import numpy as np

from ftlm_io.atomic import AppendFile, check_folder, locked, replacing, write_bytes, write_text
from ftlm_io.version import generation_tool, version
from ftlm_io.errors import FtlmError
from .workers import cap_workers
from .spec import RunSpec, SweepSpec, expand_runs, load_spec, validate_names

__all__ = ["execute", "run_sweep", "SweepReport", "SIGNALS", "summary_table",
           "read_rows", "write_boxplots"]

SIGNALS = ["plant.theta1", "plant.theta2", "plant.alpha1", "plant.alpha2",
           "reference.theta1_ref", "reference.theta2_ref", "reference.dtheta1_ref", "reference.dtheta2_ref",
           "controller.tau1", "controller.tau2"]
#: recorded too when the SSP has them: the fixed-time law's own error f1 (what its barrier
#: guard checks; the composite error for variant 1)
LAW_SIGNALS = ["controller.f1_1", "controller.f1_2"]
#: the most values a run holds in memory per step (time, SIGNALS, LAW_SIGNALS): its size estimate
RECORDED_COLUMNS = 1 + len(SIGNALS) + len(LAW_SIGNALS)
#: result columns besides the metrics of ftlm_analysis.metrics
EXTRA_COLUMNS = ["failure_time_s", "barrier_margin_law_min_rad_1", "barrier_margin_law_min_rad_2"]


def _metric_keys():
    from ftlm_analysis.metrics import KEYS
    return KEYS


def _metric_columns():
    return [f"{k}_{j}" for k in _metric_keys() for j in (1, 2)]


STATUSES = ("ok", "failed", "timeout")


# =========================================================================================
# worker side
# =========================================================================================
_LOCAL = threading.local()
_QUIET_FMU_LOG = False   # set in local pool workers: FMU log lines are captured, not echoed


def _die_with_parent(parent_pid: int) -> None:
    """Ask Linux for SIGKILL when the parent process dies (prctl PR_SET_PDEATHSIG), so a
    killed sweep (TERM or KILL) leaves no worker running; exit now if it is already gone."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):   # not Linux: the sweep still kills its workers on exit
        pass
    if os.getppid() != parent_pid:
        os._exit(1)


def _init_local_worker(parent_pid=None, folder=None):
    global _QUIET_FMU_LOG
    _QUIET_FMU_LOG = True
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is handled by the parent
    if parent_pid is not None:
        _die_with_parent(parent_pid)
    if folder is not None:   # every extraction of this worker goes below its own folder
        os.makedirs(folder, exist_ok=True)
        tempfile.tempdir = folder


_ALL_SIMS: list[dict] = []   # every thread's cache of this process


def _sims() -> dict:
    if not hasattr(_LOCAL, "sims"):
        _LOCAL.sims = {}
        _ALL_SIMS.append(_LOCAL.sims)
    return _LOCAL.sims


def _remove_at_exit(folder: Path) -> None:
    """When this (Dask worker) process ends normally, remove ``folder`` and the extraction
    folders of its cached Simulations (files only, no FMI call at exit). Local workers need
    none of this: the sweep removes their scratch folder."""
    from multiprocessing import util

    def remove():
        for sims in _ALL_SIMS:
            for sim in list(sims.values()):
                root = getattr(getattr(sim, "package", None), "root", None)
                if root is not None:
                    shutil.rmtree(root, ignore_errors=True)
        shutil.rmtree(folder, ignore_errors=True)

    # multiprocessing's finalizers also run in its child processes, where atexit does not
    util.Finalize(None, remove, exitpriority=10)


def _ssp_file(source) -> str:
    """A local path for ``source``: a path, or (name, digest, bytes) written once per process."""
    if isinstance(source, (str, os.PathLike)):
        return str(source)
    name, digest, blob = source
    folder = Path(tempfile.gettempdir()) / f"ftlm-sweep-{os.getpid()}"
    if not folder.is_dir():
        folder.mkdir(exist_ok=True)
        _remove_at_exit(folder)
    path = folder / f"{digest[:16]}-{name}"
    if not path.is_file():
        write_bytes(path, blob)
    return str(path)


# the plant's true state where its FMU reports it (FTLMPlant: theta1_true, ...), as ftlm compare
# does: on a plant with sensor models the metrics must not contain the encoder's quantisation or
# the strain gauge's noise; a plant without them (a third-party one) is measured by its outputs
TRUE_STATE = {f"plant.{n}{j}": f"plant.{n}{j}_true" for n in ("theta", "alpha") for j in (1, 2)}


def _simulation(key, source):
    from ftlm_cosim.master import Simulation
    from ssp.package import SSPPackage

    sims = _sims()
    if key not in sims:
        path = _ssp_file(source)
        with SSPPackage(path) as pkg:
            plant = pkg.components.get("plant")
            connectors = plant.connectors if plant is not None else {}
            signals = [TRUE_STATE[s] if TRUE_STATE.get(s, "").split(".", 1)[-1] in connectors else s
                       for s in SIGNALS]
            have = {f"{c.name}.{k.name}" for c in pkg.components.values() for k in c.connectors.values()
                    if k.type == "Real" and k.kind in ("input", "output")}
            law_f1 = [s for s in LAW_SIGNALS if s in have]
        sim = Simulation(path, signals=signals + law_f1)
        sim.metric_columns = {**dict(zip(SIGNALS, signals)), **{s: s for s in law_f1}}
        sims[key] = sim
    return sims[key]


def _drop_simulation(key):
    sim = _sims().pop(key, None)
    if sim is not None:
        try:
            sim.close()
        except Exception:
            pass


def warm(sources: dict) -> int:
    """Instantiate every SSP of the sweep in this worker; returns the worker's pid."""
    for key, source in sources.items():
        _simulation(key, source)
    return os.getpid()


def execute(task: dict, source) -> dict:
    """One run in this worker: never raises; returns the row's result fields."""
    from ftlm_analysis.metrics import run_metrics

    key = task["ssp_key"]
    wall0 = time.perf_counter()
    out = {"run_id": task["run_id"], "status": "failed", "error": "", "worker": f"{os.uname().nodename}:{os.getpid()}"}
    saved_stderr = sys.stderr
    captured = io.StringIO() if _QUIET_FMU_LOG else None
    try:
        if captured is not None:
            sys.stderr = captured
        sim = _simulation(key, source)
        result = sim.run(stop_time=task["stop_time"], step_size=task["step_size"],
                         parameter_set=task["parameter_set"], overrides=task["overrides"], output=None,
                         coupling=task.get("coupling"))
        data = result.data
        index = {c: i for i, c in enumerate(result.columns)}
        cols = {name: index[column] for name, column in sim.metric_columns.items()}
        bad = ~np.isfinite(data)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            out["failure_time_s"] = float(data[r, 0])
            raise FtlmError(f"diverged: {result.columns[c]} is {data[r, c]} at t = {data[r, 0]:.6g} s")

        def pair(a, b):
            return np.vstack([data[:, cols[a]], data[:, cols[b]]])

        applied = result.parameters
        k_b = [applied.get(f"controller.k_b_{j}", task["k_b"][j - 1]) for j in (1, 2)]
        k_b = [float(v) if v is not None else math.nan for v in k_b]
        m = run_metrics(time=data[:, 0], theta=pair("plant.theta1", "plant.theta2"),
                        theta_ref=pair("reference.theta1_ref", "reference.theta2_ref"),
                        dtheta_ref=pair("reference.dtheta1_ref", "reference.dtheta2_ref"),
                        alpha=pair("plant.alpha1", "plant.alpha2"), tau=pair("controller.tau1", "controller.tau2"),
                        k_b=k_b, tracking_band_deg=task["band_deg"])
        for k, (v1, v2) in m.items():
            out[f"{k}_1"], out[f"{k}_2"] = float(v1), float(v2)
        if "controller.f1_1" in cols and "controller.f1_2" in cols:
            f1 = pair("controller.f1_1", "controller.f1_2")
            for j in (0, 1):
                out[f"barrier_margin_law_min_rad_{j + 1}"] = float(np.min(k_b[j] - np.abs(f1[j])))
        out["status"] = "ok"
    except FtlmError as e:
        out["error"] = str(e)   # the master's message names the FMU's logged reason
        if getattr(e, "time", None) is not None:
            out["failure_time_s"] = float(e.time)
        _drop_simulation(key)   # a failed run may leave the FMUs in an error state
    except Exception as e:      # noqa: BLE001 - a run must never take the sweep down
        out["error"] = " ".join(f"{type(e).__name__}: {e}".split())
        _drop_simulation(key)
    finally:
        sys.stderr = saved_stderr
    out["wall_time_s"] = time.perf_counter() - wall0
    return out


# =========================================================================================
# results on disk
# =========================================================================================
def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _parse(text: str):
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


class ResultStore:
    """``runs.csv`` (one complete line appended per finished run, never rewritten),
    ``runs.parquet`` (atomic rewrites); the folder is locked while the store is open."""

    def __init__(self, folder: Path, columns: list[str], float_columns: set[str], inputs=()):
        self.folder = check_folder(folder, inputs, "sweep results")
        self._lock = locked(self.folder, "sweep results folder", folder=True)
        self._lock.__enter__()
        try:
            self._open(columns, float_columns)
        except BaseException:
            self._lock.__exit__(None, None, None)
            raise

    def _open(self, columns, float_columns):
        self.csv = self.folder / "runs.csv"
        self.parquet = self.folder / "runs.parquet"
        self.columns = columns
        self.float_columns = float_columns
        self.rows: dict[str, dict] = {}   # run_id -> row (last one wins)
        self._file = AppendFile(self.csv, "sweep results")   # a line cut short by a crash is cut off
        try:
            text = self._file.read().decode("utf-8")
        except UnicodeDecodeError:
            self._file.close()
            raise FtlmError(f"{self.csv}: not UTF-8 text: not a runs.csv of ftlm sweep") from None
        if text:
            reader = csv.reader(io.StringIO(text, newline=""))
            header = next(reader, [])
            if header != columns:
                self._file.close()
                raise FtlmError(f"{self.csv}: its columns differ from this sweep's (another spec wrote "
                                "this folder): choose another [output] path or remove the folder")
            for line in reader:
                if len(line) != len(columns):
                    continue
                row = {c: _parse(t) for c, t in zip(columns, line)}
                self.rows[row["run_id"]] = row
        else:
            self._file.append(self._line(columns))

    @staticmethod
    def _line(values) -> bytes:
        buffer = io.StringIO(newline="")
        csv.writer(buffer).writerow(values)
        return buffer.getvalue().encode("utf-8")

    def add(self, row: dict):
        self._file.append(self._line([_fmt(row.get(c)) for c in self.columns]))   # all or nothing
        self.rows[row["run_id"]] = row

    def close(self):
        self._file.close()
        if self._lock is not None:
            lock, self._lock = self._lock, None
            lock.__exit__(None, None, None)

    def ordered(self, order: dict[str, int] | None = None) -> list[dict]:
        rows = list(self.rows.values())
        if order:
            rows.sort(key=lambda r: (order.get(r["run_id"], len(order)), r["run_id"]))
        return rows

    def write_parquet(self, order=None) -> bool:
        """Rewrite runs.parquet from the rows. Without pyarrow (the parquet extra) nothing is
        written and False returned (runs.csv holds the same rows); an earlier runs.parquet,
        now out of date, is removed."""
        if not parquet_available():
            with contextlib.suppress(FileNotFoundError):
                self.parquet.unlink()
            return False
        import pyarrow as pa
        import pyarrow.parquet as pq

        rows = self.ordered(order)
        arrays = {}
        for c in self.columns:
            values = [r.get(c) for r in rows]
            if c in self.float_columns:
                arrays[c] = pa.array([math.nan if v is None else float(v) for v in values], pa.float64())
            else:
                kinds = {type(v) for v in values if v is not None}
                if kinds <= {int}:
                    arrays[c] = pa.array(values, pa.int64())
                elif kinds <= {int, float}:
                    arrays[c] = pa.array([None if v is None else float(v) for v in values], pa.float64())
                elif kinds <= {bool}:
                    arrays[c] = pa.array(values, pa.bool_())
                else:
                    arrays[c] = pa.array([None if v is None else str(v) for v in values], pa.string())
        table = pa.table(arrays, metadata={"ftlm_version": version()})
        with replacing(self.parquet, what="sweep results", lock=False) as tmp, open(tmp, "wb") as f:   # folder locked
            pq.write_table(table, f)   # a file, not a path: pyarrow refuses a path that is not UTF-8
        return True


def parquet_available() -> bool:
    """pyarrow, which writes runs.parquet, is installed (the parquet extra)."""
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def read_rows(folder) -> list[dict]:
    """The runs of a sweep folder's runs.csv (typed): the last row of each run id, in spec
    order (the ``index`` column); runs.csv itself is append-only."""
    path = Path(folder) / "runs.csv"
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = {}
        for line in reader:
            if len(line) == len(header):
                row = {c: _parse(t) for c, t in zip(header, line)}
                rows.pop(row["run_id"], None)
                rows[row["run_id"]] = row
    return sorted(rows.values(), key=lambda r: (r["index"] if isinstance(r.get("index"), int) else math.inf))


# =========================================================================================
# executors
# =========================================================================================
_JANITOR = """
import os, shutil, sys, time
if sys.stdin.buffer.read() == b"removed":   # end of file: the sweep process has ended, however it ended
    sys.exit()            # ... normally, its workers shut down and the folder removed: nothing to do
for _ in range(5):        # its workers die with it (PR_SET_PDEATHSIG): let the last writes land
    shutil.rmtree(sys.argv[1], ignore_errors=True)
    time.sleep(0.2)
shutil.rmtree(sys.argv[1], ignore_errors=True)
"""


class _Scratch:
    """The sweep's scratch folder (every worker's extractions), removed when the sweep
    ends: by :meth:`close`, or by a janitor process if the sweep process is killed."""

    def __init__(self):
        self.path = Path(tempfile.mkdtemp(prefix=f"ftlm-sweep-{os.getpid()}-"))
        try:
            self._janitor = subprocess.Popen([sys.executable, "-c", _JANITOR, str(self.path)],
                                             stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                             stderr=subprocess.DEVNULL, start_new_session=True)
        except OSError:
            self._janitor = None   # without it, a killed sweep leaves the folder behind
        self._count = 0

    def new_folder(self) -> Path:
        self._count += 1
        return self.path / f"worker-{self._count}"

    def close(self):
        shutil.rmtree(self.path, ignore_errors=True)
        if self._janitor is not None:
            with contextlib.suppress(OSError):
                if not self.path.exists():   # gone: the janitor need not wait for late writes (1 s)
                    self._janitor.stdin.write(b"removed")
                self._janitor.stdin.close()
            try:
                self._janitor.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._janitor.kill()
            self._janitor = None


def _local_worker(conn, parent_pid, folder, sources):
    """A local worker process: warm up, then run the tasks the sweep sends, in the order sent.

    Messages to the sweep: ``("ready", pid)`` or ``("failed", reason)`` after warm-up, then
    ``("done", result, finished)`` per run, ``finished`` being this process's
    ``time.monotonic()`` after the run (the clock is system-wide, so the sweep can start the
    next queued run's timeout from it). A task is only read once the previous result is sent,
    so a run queued behind the one running has not started when this process dies."""
    _init_local_worker(parent_pid, folder)
    try:
        pid = warm(sources)
    except Exception as e:   # noqa: BLE001 - said by the sweep in one line
        conn.send(("failed", " ".join(str(e).split()) or type(e).__name__))
        return
    conn.send(("ready", pid))
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):   # the sweep has gone
            return
        if task is None:   # the sweep is done
            return
        result = execute(task, sources[task["ssp_key"]])
        conn.send(("done", result, time.monotonic()))


def _death(exitcode) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exit code {exitcode}" if exitcode is not None else "connection lost"


class _Slot:
    """One local worker process and the runs it holds, in the order it runs them: the first
    is running (since :attr:`started`), the others wait in its pipe (not started)."""

    def __init__(self, ctx, sources, folder: Path | None = None):
        self.folder = folder
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(target=_local_worker, daemon=True,
                                   args=(child, os.getpid(), None if folder is None else str(folder), sources))
        try:
            self.process.start()
        finally:
            child.close()   # only the worker holds its end: its death is an end of file here
        self.ready = False
        self.held = deque()    # (run, task, sent at)
        self.started = 0.0     # time.monotonic() when the first held run started

    def send(self, run, task) -> bool:
        """Hand the worker a run; False if it has died (:meth:`receive` then says so)."""
        now = time.monotonic()
        try:
            self.conn.send(task)
        except OSError:
            return False
        if not self.held:
            self.started = now   # an idle worker starts the run as it arrives
        self.held.append((run, task, now))
        return True

    def finished(self, finished_at: float):
        """The first held run's result arrived: the next held run started when the worker
        finished the first (or when it was sent, if that was later)."""
        run, _, _ = self.held.popleft()
        if self.held:
            self.started = max(self.held[0][2], min(finished_at, time.monotonic()))
        return run

    def receive(self):
        """The messages waiting from the worker, and whether it has died (after them)."""
        messages = []

        def drain():
            try:
                while self.conn.poll():
                    messages.append(self.conn.recv())
            except (EOFError, OSError):
                return True
            return False

        dead = drain()
        if not dead and self.process.exitcode is not None:
            drain()   # it died after the last poll: everything it sent is in the pipe now
            dead = True
        return messages, dead

    def kill(self):
        with contextlib.suppress(ProcessLookupError, OSError):
            self.process.kill()
        self.process.join()   # reaped: a SIGKILLed process may still hold files for a moment
        self.conn.close()
        self.remove_folder()

    def ask_to_stop(self):
        """An idle worker exits when it reads ``None``."""
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)

    def join(self, wait=10.0):
        """Wait for the worker to exit (after :meth:`ask_to_stop`); killed if it does not."""
        self.process.join(wait)
        if self.process.exitcode is None:
            self.kill()
        else:
            self.conn.close()

    def remove_folder(self):
        """Remove this worker's extraction folder (once its process is gone)."""
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


class LocalBackend:
    """``workers`` local worker processes, each holding up to ``1 + QUEUED`` runs: the one it
    runs and the next, already in its pipe, so that it starts the next run as soon as it has
    sent a result instead of waiting for this process to receive it and send another."""

    name = "local"
    QUEUED = 1   # runs waiting in each worker's pipe behind the one it runs

    def __init__(self, workers: int, sources: dict):
        import multiprocessing as mp

        # spawn: a clean interpreter per worker (no inherited FMU or thread state)
        self.ctx = mp.get_context("spawn")
        self.sources = sources
        self.scratch = _Scratch()
        self.slots = []
        try:
            for _ in range(workers):
                self.slots.append(_Slot(self.ctx, sources, self.scratch.new_folder()))
        except BaseException:
            self.close()
            raise
        self.capacity = workers

    def start(self):
        """Wait for every worker's warm-up (imports, FMU instantiation); an error is one line."""
        while not all(s.ready for s in self.slots):
            self._wait([s for s in self.slots if not s.ready], 1.0)
            for i, s in enumerate(self.slots):
                if not s.ready and self._take(s, *s.receive(), None, None):
                    self._replace(i)   # died right after its warm-up: start another

    def _wait(self, slots, timeout):
        from multiprocessing.connection import wait

        return wait([s.conn for s in slots] + [s.process.sentinel for s in slots], timeout=timeout)

    def _take(self, s, messages, dead, on_done, tasks):
        """Handle a worker's messages; True if it died (the caller replaces it)."""
        for message in messages:
            if message[0] == "ready":
                s.ready = True
            elif message[0] == "failed":
                raise FtlmError(f"worker start-up failed: {message[1]}")
            else:   # ("done", result, finished at)
                on_done(s.finished(message[2]), message[1])
        if not dead:
            return False
        s.process.join(1.0)   # its exit code, for the message
        if not s.ready:
            raise FtlmError(f"worker start-up failed: worker process died ({_death(s.process.exitcode)})")
        if s.held:   # the run it was running crashed it; the ones queued behind it go back, unstarted
            run, _, _ = s.held.popleft()
            tasks.extendleft(reversed([(r, t) for r, t, _ in s.held]))
            s.held.clear()
            on_done(run, {"run_id": run.run_id, "status": "failed",
                          "error": f"worker process died ({_death(s.process.exitcode)})",
                          "wall_time_s": time.monotonic() - s.started})
        return True

    def loop(self, tasks: deque, timeout, on_done):
        while tasks or any(s.held for s in self.slots):
            self._dispatch(tasks)
            wait_for = 1.0
            running = [s for s in self.slots if s.held]
            if timeout and running:
                wait_for = max(0.01, min(wait_for, min(s.started for s in running) + timeout - time.monotonic()))
            self._wait(self.slots, wait_for)
            for i, s in enumerate(self.slots):
                if self._take(s, *s.receive(), on_done, tasks):
                    self._replace(i)
            now = time.monotonic()
            for i, s in enumerate(self.slots):
                if timeout and s.held and now - s.started > timeout:
                    run, _, _ = s.held.popleft()
                    tasks.extendleft(reversed([(r, t) for r, t, _ in s.held]))   # not started: run elsewhere
                    s.held.clear()
                    self._replace(i)
                    on_done(run, {"run_id": run.run_id, "status": "timeout",
                                  "error": f"no result after {timeout:g} s: worker process killed and replaced",
                                  "wall_time_s": now - s.started})

    def _dispatch(self, tasks: deque):
        """Idle workers first, then one run queued behind each busy one while at least as many
        runs are left as workers (near the end a run waits for a free worker instead of
        queueing behind a busy one while another worker idles)."""
        for depth in range(1 + self.QUEUED):
            for s in self.slots:
                if s.ready and tasks and len(s.held) == depth and (depth == 0 or len(tasks) >= len(self.slots)):
                    run, task = tasks.popleft()
                    if not s.send(run, task):   # it has died: the next receive() replaces it
                        tasks.appendleft((run, task))

    def _replace(self, i):
        self.slots[i].kill()
        self.slots[i] = _Slot(self.ctx, self.sources, self.scratch.new_folder())

    def close(self):
        try:
            for s in self.slots:
                if not s.held:
                    s.ask_to_stop()   # all at once: they exit in parallel
            for s in self.slots:
                if s.held:            # interrupted in a run: killed
                    s.kill()
                else:
                    s.join()
        finally:
            self.scratch.close()


class DaskBackend:
    name = "dask"

    def __init__(self, scheduler, sources: dict):
        from ftlm_io.extras import require

        distributed = require("distributed", "batch", "a sweep on a Dask cluster (--scheduler)")
        self.client = scheduler if hasattr(scheduler, "submit") else distributed.Client(scheduler)
        self._own = self.client is not scheduler
        self.sources = {}
        for key, path in sources.items():
            blob = Path(path).read_bytes()
            import hashlib
            payload = (Path(path).name, hashlib.sha256(blob).hexdigest(), blob)
            self.sources[key] = self.client.scatter(payload, broadcast=True, hash=False)
        self.capacity = max(1, sum(self.client.nthreads().values()))

    def start(self):
        pass

    def loop(self, tasks: deque, timeout, on_done):
        from distributed import wait as dask_wait

        running = {}   # future -> (run, started)
        while tasks or running:
            while tasks and len(running) < self.capacity:
                run, task = tasks.popleft()
                f = self.client.submit(execute, task, self.sources[task["ssp_key"]], pure=False)
                running[f] = (run, time.monotonic())
            wait_for = 1.0
            if timeout:
                wait_for = max(0.05, min(wait_for, min(st + timeout - time.monotonic() for _, st in running.values())))
            try:
                dask_wait(list(running), timeout=wait_for, return_when="FIRST_COMPLETED")
            except Exception:   # distributed raises TimeoutError when nothing finished
                pass
            now = time.monotonic()
            for f in list(running):
                run, started = running[f]
                if f.done():
                    del running[f]
                    try:
                        result = f.result()
                    except Exception as e:
                        result = {"run_id": run.run_id, "status": "failed",
                                  "error": " ".join(f"dask task failed: {type(e).__name__}: {e}".split()),
                                  "wall_time_s": now - started}
                    on_done(run, result)
                elif timeout and now - started > timeout:
                    del running[f]
                    where = [w for w, keys in self.client.processing().items() if f.key in keys]
                    f.cancel()
                    if where:
                        try:
                            self.client.restart_workers(where, raise_for_error=False)
                        except Exception:
                            pass
                    on_done(run, {"run_id": run.run_id, "status": "timeout",
                                  "error": f"no result after {timeout:g} s: task cancelled, worker restarted",
                                  "wall_time_s": now - started})

    def close(self):
        if self._own:
            self.client.close()


# =========================================================================================
# the sweep
# =========================================================================================
class SweepReport:
    def __init__(self, folder, total, skipped, counts, wall, rows, summary_path, plot_path):
        self.folder, self.total, self.skipped, self.counts = folder, total, skipped, counts
        self.wall, self.rows, self.summary_path, self.plot_path = wall, rows, summary_path, plot_path
        self.parquet_path = None   # runs.parquet once written (it needs the parquet extra)

    def __str__(self):
        c = self.counts
        return (f"{self.total} runs ({self.skipped} already done, {c['ok']} ok, {c['failed']} failed, "
                f"{c['timeout']} timeout this time) in {self.wall:.1f} s -> {self.folder}")


class _Progress:
    def __init__(self, total, quiet):
        self.total, self.quiet = total, quiet
        self.done = 0
        self.counts = {s: 0 for s in STATUSES}
        self.t0 = time.monotonic()
        self.last = 0.0
        self.tty = sys.stderr.isatty()

    def update(self, status, force=False):
        if status:
            self.done += 1
            self.counts[status] = self.counts.get(status, 0) + 1
        if self.quiet:
            return
        now = time.monotonic()
        if not force and not self.tty and now - self.last < 5.0 and self.done < self.total:
            return
        self.last = now
        el = now - self.t0
        rate = self.done / el * 60 if el > 0 else 0.0
        eta = (self.total - self.done) / (self.done / el) if self.done else math.nan
        width = 24
        fill = int(width * self.done / self.total) if self.total else width
        line = (f"ftlm sweep: [{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} "
                f"(ok {self.counts['ok']}, failed {self.counts['failed']}, timeout {self.counts['timeout']}) "
                f"{rate:.1f} runs/min" + (f", ETA {eta:.0f} s" if math.isfinite(eta) else ""))
        sys.stderr.write(("\r" + line) if self.tty else (line + "\n"))
        sys.stderr.flush()

    def finish(self):
        if not self.quiet and self.tty:
            sys.stderr.write("\n")


def _k_b_fallback(parameter_set, overrides: dict, parameter_sets) -> list:
    # a controller without k_b (PSF) is scored against the barrier of the run's parameter set
    base = (parameter_sets or {}).get(parameter_set or "", {})
    return [overrides.get(f"controller.k_b_{j}", base.get(f"controller.k_b_{j}")) for j in (1, 2)]


def columns_for(spec: SweepSpec) -> tuple[list[str], set[str]]:
    metric = _metric_columns() + EXTRA_COLUMNS
    cols = (["run_id", "index", "controller", "ssp", "grid_index", "sample"] + list(spec.label_keys)
            + spec.swept_keys + ["status", "error", "wall_time_s", "worker"] + metric)
    return cols, set(metric) | {"wall_time_s"}


def run_sweep(spec: SweepSpec, runs: list[RunSpec] | None = None, *, workers: int | None = None,
              scheduler=None, timeout: float | None = None, retry_failed: bool = False,
              quiet: bool = False, checkpoint_s: float = 30.0, extra_keys=(),
              parameter_sets=None) -> SweepReport:
    own_sets = [r.experiment["parameter_set"] for r in runs or () if "parameter_set" in r.experiment]
    validate_names(spec, extra_keys=extra_keys, warn=not quiet, extra_sets=own_sets,
                   values_per_step=RECORDED_COLUMNS)
    if runs is None:
        runs = expand_runs(spec)
    timeout = timeout if timeout is not None else spec.timeout
    if timeout is not None and not timeout > 0:
        raise FtlmError(f"--timeout {timeout!r}: must be > 0 seconds")
    columns, float_cols = columns_for(spec)
    order = {r.run_id: r.index for r in runs}
    if len(order) != len(runs):
        raise FtlmError(f"{spec.source}: two runs have the same parameters (a repeated grid value?)")
    inputs = list(spec.ssps) + [p for p in [Path(spec.parameter_set or "")] if spec.parameter_set and p.is_file()]
    store = ResultStore(spec.output, columns, float_cols, inputs=inputs)
    try:
        return _run(spec, runs, store, order, workers, scheduler, timeout, retry_failed, quiet, checkpoint_s,
                    parameter_sets)
    finally:
        store.close()


def _run(spec, runs, store, order, workers, scheduler, timeout, retry_failed, quiet, checkpoint_s,
         parameter_sets) -> SweepReport:
    done_ids = {rid for rid, row in store.rows.items()
                if rid in order and (row.get("status") == "ok" or not retry_failed)}
    todo = [r for r in runs if r.run_id not in done_ids]
    sources = {r.ssp.name: str(r.ssp) for r in runs}
    tasks = deque()
    for r in todo:
        parameter_set = r.setting(spec, "parameter_set")
        tasks.append((r, {"run_id": r.run_id, "ssp_key": r.ssp.name, "stop_time": spec.stop_time,
                          "step_size": r.setting(spec, "step_size"), "parameter_set": parameter_set,
                          "coupling": r.setting(spec, "coupling"), "overrides": r.overrides,
                          "k_b": _k_b_fallback(parameter_set, r.overrides, parameter_sets),
                          "band_deg": spec.band_deg}))
    progress = _Progress(len(todo), quiet)
    # never more local workers than usable cores (more only share them), nor than runs to do
    # (--workers 32 for one run starts one); a Dask cluster sizes itself
    if scheduler is None:
        workers = cap_workers(workers)
    workers = max(1, min(workers or 1, len(todo) or 1))
    if not quiet:
        where = f"Dask scheduler {scheduler}" if scheduler is not None else \
            f"{workers} local worker process(es)"
        sys.stderr.write(f"ftlm sweep: {len(runs)} runs, {len(done_ids)} already in {store.csv}, "
                         f"{len(todo)} to run on {where}\n")
    if not parquet_available():   # said also when quiet: a file the folder would otherwise have
        sys.stderr.write(f"ftlm sweep: {store.parquet} is not written: it needs pyarrow, which comes with the "
                         "parquet extra: pip install 'ftlm[parquet]' (runs.csv holds the same runs)\n")
    last_checkpoint = [time.monotonic()]

    def on_done(run: RunSpec, result: dict):
        row = {"run_id": run.run_id, "index": run.index, "controller": run.controller, "ssp": str(run.ssp),
               "grid_index": run.grid_index, "sample": run.sample, **run.labels, **run.values}
        row.update(result)
        store.add(row)
        progress.update(row["status"])
        if time.monotonic() - last_checkpoint[0] > checkpoint_s:
            store.write_parquet(order)
            last_checkpoint[0] = time.monotonic()

    wall0 = time.perf_counter()
    startup = 0.0
    backend = None
    try:
        if todo:
            backend = (DaskBackend(scheduler, sources) if scheduler is not None
                       else LocalBackend(workers, sources))
            backend.start()
            startup = time.perf_counter() - wall0
            backend.loop(tasks, timeout, on_done)
    finally:
        progress.finish()
        try:
            if backend is not None:
                backend.close()
        finally:
            wrote_parquet = store.write_parquet(order)
    wall = time.perf_counter() - wall0
    rows = [row for row in store.ordered(order) if row["run_id"] in order]
    summary = spec.output / "summary.md"
    write_text(summary, summary_table(rows, title=spec.source), what="sweep summary", lock=False)
    plot = write_boxplots(rows, spec.output / "boxplots.png", title=spec.source)
    report = SweepReport(spec.output, len(runs), len(done_ids), progress.counts, wall, rows, summary, plot)
    report.startup = startup   # worker start-up (spawn, imports, FMU instantiation) before the first run
    report.parquet_path = store.parquet if wrote_parquet else None
    return report


# =========================================================================================
# summary
# =========================================================================================
PERCENTILES = (5, 25, 50, 75, 95)


def _stats(values) -> dict:
    v = np.array([x for x in values if isinstance(x, (int, float)) and x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return {"count": 0}
    d = {"count": int(v.size), "mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
         "min": float(v.min()), "max": float(v.max())}
    for p in PERCENTILES:
        d[f"p{p}"] = float(np.percentile(v, p))
    return d


def _f(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:.4g}"


def summary_table(rows: list[dict], title: str = "sweep") -> str:
    """Markdown: per controller, the distribution of every metric over its ok runs."""
    controllers = sorted({r["controller"] for r in rows})
    heads = ["count", "mean", "std", "min"] + [f"p{p}" for p in PERCENTILES] + ["max"]
    lines = [f"# Sweep summary: {title}", "",
             f"{len(rows)} runs. Statistics over the runs with status ok (finite values only); "
             "metric definitions: `ftlm_analysis/metrics.py`, suffix _1/_2 = joint/link 1/2.", "",
             f"Written by {generation_tool()}.", ""]
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        counts = {s: sum(1 for r in mine if r["status"] == s) for s in STATUSES}
        lines += [f"## {c}", "",
                  f"runs: {len(mine)} (ok {counts['ok']}, failed {counts['failed']}, timeout {counts['timeout']})", ""]
        ok = [r for r in mine if r["status"] == "ok"]
        lines.append("| metric | " + " | ".join(heads) + " |")
        lines.append("|---|" + "---|" * len(heads))
        for col in _metric_columns() + ["wall_time_s"]:
            s = _stats([r.get(col) for r in (ok if col != "wall_time_s" else mine)])
            lines.append(f"| {col} | " + " | ".join(str(s["count"]) if h == "count" else _f(s.get(h))
                                                      for h in heads) + " |")
        failed = [r for r in mine if r["status"] != "ok"]
        if failed:
            lines += ["", "Not ok:", ""]
            for r in failed[:20]:
                lines.append(f"* `{r['run_id']}` ({r['status']}): {r.get('error') or ''}")
            if len(failed) > 20:
                lines.append(f"* ... {len(failed) - 20} more in runs.csv")
        lines.append("")
    return "\n".join(lines)


def write_boxplots(rows: list[dict], path: Path, title: str = "sweep") -> Path | None:
    """One box plot per metric: a box per controller and joint (ok runs)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ftlm_analysis.metrics import unit_of

    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return None
    keys = _metric_keys()
    controllers = sorted({r["controller"] for r in ok})
    ncols = 4
    nrows = math.ceil(len(keys) / ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.2 * nrows))
    FigureCanvasAgg(fig)
    for i, k in enumerate(keys):
        ax = fig.add_subplot(nrows, ncols, i + 1)
        data, labels = [], []
        for c in controllers:
            for j in (1, 2):
                v = [r[f"{k}_{j}"] for r in ok if r["controller"] == c and isinstance(r.get(f"{k}_{j}"), float)
                     and math.isfinite(r[f"{k}_{j}"])]
                data.append(v if v else [math.nan])
                labels.append(f"{c}\n{j}")
        ax.boxplot(data, tick_labels=labels) if _has_tick_labels() else ax.boxplot(data, labels=labels)
        ax.set_title(k, fontsize=8)
        ax.set_ylabel(unit_of(k), fontsize=8)
        ax.set_xlabel("controller / joint", fontsize=7)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{title}: {len(ok)} ok runs (box per controller / joint)")
    # leave the top strip to the figure title so that it does not overlap the first row's
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / fig.get_figheight()))
    path = Path(path)
    with replacing(path) as tmp:
        fig.savefig(tmp, dpi=90)
    return path


def _has_tick_labels():
    import matplotlib
    major, minor = (int(x) for x in matplotlib.__version__.split(".")[:2])
    return (major, minor) >= (3, 9)


def sweep_from_file(path, **kwargs) -> SweepReport:
    return run_sweep(load_spec(path), **kwargs)
