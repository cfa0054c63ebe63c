"""Safe result files: one mechanism for every file ``ftlm`` writes.

What users of ``rsync`` or ``sqlite`` expect of a tool that writes files:

* **Whole or not at all.** A final file is written into a temporary file created
  exclusively (``O_CREAT|O_EXCL|O_NOFOLLOW``: never an existing file, never through a
  symbolic link) in the target's own folder, then renamed over the target. A reader,
  or a run interrupted half-way, sees the old file or the new one, never a mix.
  The temporary file gets the permissions of a new file (``0666`` minus the umask,
  like ``open()``), so the result does too.
* **Only onto what may be replaced.** :func:`check_target` refuses a target that is
  a directory, a symbolic link, anything but a regular file (``/dev/null``, a FIFO,
  a socket) or one of the command's input files, with one line.
* **One writer at a time.** :func:`locked` takes an advisory lock (``fcntl.flock``
  on ``.<name>.ftlm-lock`` beside the target, or ``.ftlm.lock`` inside a results folder):
  a second writer fails at once with one line naming the process that holds it.
  The lock file is removed on release (the holder unlinks it while locked; a taker
  checks that the file it locked is still the one at the path, so a lock file
  removed under it is retried).
* **Names of our own.** Every file we put beside a target (temporary, lock, partial
  result) is named from the target's name and fits the folder's name limit (255 bytes):
  a long name's stem is cut and ends in ``~`` and 8 hex digits of a hash of the whole name.
  The rows of a failed run are kept in ``<stem>.ftlm-partial<suffix>`` (:func:`partial_path`),
  a lock in ``.<name>.ftlm-lock``: names reserved for this, a result may not be named so
  (:func:`check_target`), so neither lands on, or is removed in place of, a file of the user's.
* **Disk full.** Every failure to write is one :class:`FtlmError` naming the file;
  the old file is left as it was. :class:`RecordFile` (a file written as a stream
  of complete records: the master's CSV) cuts a failed write back to the last
  complete record, so a partial result holds only complete rows.

Imports nothing of ours but the error type.
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import secrets
import stat
import sys
import threading
import time
from pathlib import Path

from .errors import FtlmError

__all__ = ["check_target", "check_folder", "same_file", "locked", "replacing", "write_text", "write_bytes",
           "RecordFile", "AppendFile", "partial_path", "PARTIAL_TAG"]

_NEW_FILE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
_MODE = 0o666   # the kernel applies the umask, as for open()


PARTIAL_TAG = ".ftlm-partial"   # in the name of a failed run's rows, and in no result's name
LOCK_SUFFIX = ".ftlm-lock"      # a file's lock beside it: .<name>.ftlm-lock (a user's .<name>.lock is not ours)


def _name_limit(folder: Path) -> int:
    try:
        return os.pathconf(folder if folder.is_dir() else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _beside(target: Path, prefix: str, tag: str, suffix: str | None = None) -> Path:
    """``prefix + stem + tag + suffix`` in ``target``'s folder, within the folder's name limit:
    a stem too long is cut and followed by ``~`` and 8 hex digits of a hash of the whole name."""
    suffix = target.suffix if suffix is None else suffix
    stem = target.name[:len(target.name) - len(target.suffix)] if target.suffix else target.name
    name = f"{prefix}{stem}{tag}{suffix}"
    limit = _name_limit(target.parent)
    if len(os.fsencode(name)) <= limit:
        return target.with_name(name)
    digest = hashlib.sha256(os.fsencode(target.name)).hexdigest()[:8]
    if len(os.fsencode(f"{prefix}~{digest}{tag}{suffix}")) > limit:
        suffix = ""   # a suffix alone over the limit: dropped
    room = limit - len(os.fsencode(f"{prefix}~{digest}{tag}{suffix}"))
    cut = os.fsencode(stem)[:max(0, room)]
    return target.with_name(f"{prefix}{os.fsdecode(cut)}~{digest}{tag}{suffix}")


def partial_path(final) -> Path:
    """Where a failed or interrupted run writing ``final`` keeps its rows:
    ``<stem>.ftlm-partial<suffix>`` (``.csv`` when ``final`` has no suffix)."""
    final = Path(final)
    return _beside(final, "", PARTIAL_TAG, final.suffix or ".csv")


def _why(error: OSError) -> str:
    return error.strerror or str(error) or type(error).__name__


def same_file(a, b) -> bool:
    """Whether two paths name the same file (through links, relative parts, hard links)."""
    try:
        if os.path.realpath(a) == os.path.realpath(b):
            return True
        return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def check_target(path, inputs=(), what="output", replace_link=False) -> Path:
    """``path`` if a result may be written there (it may not exist yet), else FtlmError.

    Refused: a directory, a symbolic link (unless ``replace_link``: the link itself is
    then replaced by the rename, never followed), anything but a regular file, one of
    ``inputs`` (the files the command reads), a parent that is not a folder.
    """
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise FtlmError(f"{path}: cannot write the {what} there: {_why(e)}") from None
    link = st is not None and stat.S_ISLNK(st.st_mode)
    if PARTIAL_TAG in path.name and not replace_link:
        raise FtlmError(f"{path}: names with {PARTIAL_TAG} are where ftlm keeps the rows of failed runs: "
                        f"choose another name for the {what}")
    if path.name.endswith(LOCK_SUFFIX):
        raise FtlmError(f"{path}: names ending in {LOCK_SUFFIX} are ftlm's lock files: choose another name "
                        f"for the {what}")
    if link and not replace_link:
        raise FtlmError(f"{path}: is a symbolic link: the {what} is not written through it "
                        "(give the path of a regular file)")
    if st is not None and not link:
        if stat.S_ISDIR(st.st_mode):
            raise FtlmError(f"{path}: is a directory, not a file for the {what}")
        if not stat.S_ISREG(st.st_mode):
            raise FtlmError(f"{path}: is {_kind(st.st_mode)}: refusing to replace it with the {what}")
    for source in inputs if not link else ():   # a link is replaced, not followed: its target is safe
        if source is not None and same_file(path, source):
            raise FtlmError(f"{path}: is an input of this command ({source}): refusing to overwrite it "
                            f"with the {what}")
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise FtlmError(f"{path}: {parent} is not a folder")
    return path


def check_folder(path, inputs=(), what="results") -> Path:
    """``path`` if it is (or can become) a folder for results, else FtlmError."""
    path = Path(path)
    if path.is_symlink() and not path.is_dir():
        raise FtlmError(f"{path}: is a symbolic link to no folder: not a folder for the {what}")
    if path.exists() and not path.is_dir():
        raise FtlmError(f"{path}: exists and is not a folder: not a folder for the {what}")
    for source in inputs:
        if source is not None and same_file(path, source):
            raise FtlmError(f"{path}: is an input of this command: not a folder for the {what}")
    return path


# -- locks -----------------------------------------------------------------------------------
# lock file path -> [fd, depth]: re-entrant within this process (the CLI takes the lock of
# an output early, the writer takes it again), exclusive between processes
_HELD: dict[str, list] = {}


def _lock_path(target: Path, folder: bool) -> Path:
    return target / ".ftlm.lock" if folder else _beside(target, ".", target.suffix, LOCK_SUFFIX)


def _holder(fd) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        text = os.read(fd, 400).decode("utf-8", "replace").strip()
    except OSError:
        text = ""
    return text or "a process that has not said which yet"


def _acquire(lock: Path, target: Path, what: str) -> int:
    for _ in range(100):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, _MODE)
        except OSError as e:
            raise FtlmError(f"{target}: cannot lock the {what} ({lock.name}): {_why(e)}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            holder = _holder(fd)
            os.close(fd)
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise FtlmError(f"{target}: another process is writing this {what} ({holder}): "
                                "wait for it to finish or choose another path") from None
            raise FtlmError(f"{target}: cannot lock the {what}: {_why(e)}") from None
        try:
            mine, there = os.fstat(fd), os.stat(lock, follow_symlinks=False)
        except FileNotFoundError:   # the holder removed it as we locked it: take a new one
            os.close(fd)
            continue
        if (mine.st_dev, mine.st_ino) != (there.st_dev, there.st_ino):
            os.close(fd)
            continue
        try:
            label = " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])[:200] if sys.argv and sys.argv[0] else "python"
            note = f"pid {os.getpid()}: {label}, since {time.strftime('%Y-%m-%d %H:%M:%S')}"
            with contextlib.suppress(OSError):   # who holds it is for the message of a second writer only
                os.ftruncate(fd, 0)
                os.write(fd, note.encode("utf-8", "surrogateescape"))   # argv may hold any bytes of a path
        except BaseException:   # never a lock left behind by a failure of ours
            with contextlib.suppress(OSError):
                os.unlink(lock)
            os.close(fd)
            raise
        return fd
    raise FtlmError(f"{target}: cannot lock the {what}: its lock file keeps changing")


@contextlib.contextmanager
def locked(target, what="output", folder=False):
    """Hold the advisory lock of ``target`` (a file, or with ``folder`` a results folder)."""
    target = Path(target)
    if folder:
        target.mkdir(parents=True, exist_ok=True)
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
    lock = _lock_path(target, folder)
    key = os.path.realpath(lock)
    held = _HELD.get(key)
    if held is not None:
        held[1] += 1
    else:
        _HELD[key] = [_acquire(lock, target, what), 1]
    try:
        yield
    finally:
        entry = _HELD[key]
        entry[1] -= 1
        if entry[1] == 0:
            del _HELD[key]
            with contextlib.suppress(OSError):
                os.unlink(lock)   # while still locked: a waiting taker sees the file is gone
            os.close(entry[0])


# -- temporary files -------------------------------------------------------------------------
def _new_temporary(target: Path) -> tuple[int, Path]:
    """An exclusively created, hidden temporary file beside ``target`` with its suffix
    (tools that go by the extension, like matplotlib's savefig, still work)."""
    for _ in range(100):
        temporary = _beside(target, ".", f".{secrets.token_hex(4)}.tmp")
        try:
            return os.open(temporary, _NEW_FILE, _MODE), temporary
        except FileExistsError:
            continue
        except OSError as e:
            raise FtlmError(f"{target}: cannot create a file in {target.parent}: {_why(e)}") from None
    raise FtlmError(f"{target}: cannot create a temporary file in {target.parent}")


def _write_all(fd, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _sync(temporary: Path) -> None:
    fd = os.open(temporary, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def replacing(path, inputs=(), what="output", lock=True):
    """Yield the path of a new, empty temporary file beside ``path`` (created exclusively);
    on success it is renamed over ``path``, on failure removed (the old file stays).

    An OSError while writing becomes one FtlmError naming ``path``.
    """
    path = check_target(path, inputs, what)
    path.parent.mkdir(parents=True, exist_ok=True)
    with locked(path, what) if lock else contextlib.nullcontext():
        fd, temporary = _new_temporary(path)
        os.close(fd)
        try:
            yield temporary
            _sync(temporary)
            os.replace(temporary, path)
        except OSError as e:
            raise FtlmError(f"{path}: cannot write the {what}: {_why(e)}; "
                            "the previous file, if any, is unchanged") from None
        finally:
            with contextlib.suppress(OSError):
                os.unlink(temporary)


def write_bytes(path, data: bytes, inputs=(), what="output", lock=True) -> None:
    """Write ``data`` to ``path`` whole or not at all."""
    with replacing(path, inputs, what, lock) as temporary:
        fd = os.open(temporary, os.O_WRONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
        try:
            _write_all(fd, data)
        finally:
            os.close(fd)


def write_text(path, text: str, inputs=(), what="output", lock=True) -> None:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all. A path in the text that is not
    UTF-8 (os.fsdecode's surrogate escapes) is written as the bytes of its name."""
    write_bytes(path, text.encode("utf-8", "surrogateescape"), inputs, what, lock)


class RecordFile:
    """A final file written as a stream of complete records (the master's CSV rows).

    Records go to an exclusive temporary file beside the target, under the target's
    lock. :meth:`write` is all or nothing: a failed write (disk full) is cut back to
    the last complete record and raised as one FtlmError naming the file.
    :meth:`commit` renames the temporary file over the target (and removes an outdated
    ``partial``); :meth:`keep_partial`
    renames it to ``partial`` (a symbolic link there is replaced, not followed) when
    it holds at least one record after the header, else removes it.

    The records reach the disk while they are written: every ``SYNC_BYTES`` an fdatasync runs on
    a thread of its own (it waits for the disk, not the CPU), so the fsync that makes the file
    durable before :meth:`commit` publishes it has only the tail left to write, instead of
    holding the end of the run for the whole file.
    """

    SYNC_BYTES = 4 << 20

    def __init__(self, path, inputs=(), what="output", partial=None):
        self.final = check_target(path, inputs, what)
        self.what = what
        self.partial = Path(partial) if partial is not None else None
        if self.partial is not None:
            # a link planted at the partial name is replaced by the rename, never followed
            check_target(self.partial, inputs, f"partial {what}", replace_link=True)
        self.final.parent.mkdir(parents=True, exist_ok=True)
        self._lock = locked(self.final, what)
        self._lock.__enter__()
        try:
            self._fd, self.temporary = _new_temporary(self.final)
        except BaseException:
            self._lock.__exit__(None, None, None)
            raise
        self.size = 0          # bytes of complete records on disk
        self.records = 0
        self.failed = ""
        self._synced = 0       # bytes handed to the last background fdatasync
        self._sync = None      # that fdatasync's thread

    def write(self, data: bytes, records: int = 1) -> None:
        try:
            _write_all(self._fd, data)
        except OSError as e:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, self.size)
            self.failed = f"{self.final}: cannot write the {self.what}: {_why(e)}"
            raise FtlmError(self.failed) from None
        self.size += len(data)
        self.records += records
        if self.size - self._synced >= self.SYNC_BYTES and not (self._sync and self._sync.is_alive()):
            self._synced = self.size
            self._sync = threading.Thread(target=_datasync, args=(self._fd,), name="ftlm-datasync", daemon=True)
            self._sync.start()

    def _join_sync(self):
        if self._sync is not None:
            self._sync.join()
            self._sync = None

    def _close(self):
        self._join_sync()   # the fd stays open until its fdatasync is done (never a reused number)
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)

    def _release(self):
        if self._lock is not None:
            lock, self._lock = self._lock, None
            lock.__exit__(None, None, None)

    def commit(self) -> Path:
        try:
            self._join_sync()
            os.fsync(self._fd)
            self._close()
            os.replace(self.temporary, self.final)
        except OSError as e:
            self.discard()
            raise FtlmError(f"{self.final}: cannot write the {self.what}: {_why(e)}") from None
        if self.partial is not None:   # an earlier failed run's rows are outdated now
            with contextlib.suppress(OSError):
                if not stat.S_ISDIR(os.lstat(self.partial).st_mode):
                    os.unlink(self.partial)
        self._release()
        return self.final

    def keep_partial(self, minimum_records: int = 1) -> Path | None:
        """The partial file's path, or None when there was nothing worth keeping."""
        self._close()
        try:
            if self.partial is None or self.records < minimum_records:
                with contextlib.suppress(OSError):
                    os.unlink(self.temporary)
                return None
            try:
                os.replace(self.temporary, self.partial)
                return self.partial
            except OSError:   # e.g. a folder in the way: keep the temporary file itself
                return self.temporary
        finally:
            self._release()

    def discard(self) -> None:
        self._close()
        with contextlib.suppress(OSError):
            os.unlink(self.temporary)
        self._release()


def _datasync(fd: int) -> None:
    # only an early start of the commit's fsync: an error here is the commit's to report
    with contextlib.suppress(OSError):
        os.fdatasync(fd)


class AppendFile:
    """A results file that only ever grows by complete lines (a sweep's ``runs.csv``).

    Opened with ``O_APPEND|O_NOFOLLOW`` (a regular file only); a last line cut short
    by a crash is cut off first, so a new line never continues a broken one. A failed
    append is cut back to the previous size and raised as one FtlmError.
    """

    def __init__(self, path, what="results"):
        self.path = check_target(path, (), what)
        self.what = what
        try:
            self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW | os.O_CLOEXEC,
                               _MODE)
        except OSError as e:
            raise FtlmError(f"{self.path}: cannot open the {what}: {_why(e)}") from None
        self.size = self._cut_broken_line()

    def _cut_broken_line(self) -> int:
        size = os.fstat(self._fd).st_size
        if size == 0:
            return 0
        keep, position = 0, size
        while position > 0:   # find the last newline, reading backwards in blocks
            start = max(0, position - 65536)
            block = os.pread(self._fd, position - start, start)
            found = block.rfind(b"\n")
            if found >= 0:
                keep = start + found + 1
                break
            position = start
        if keep != size:
            os.ftruncate(self._fd, keep)
        return keep

    def read(self) -> bytes:
        return os.pread(self._fd, self.size, 0) if self.size else b""

    def append(self, data: bytes) -> None:
        try:
            _write_all(self._fd, data)
        except OSError as e:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, self.size)
            raise FtlmError(f"{self.path}: cannot write the {self.what}: {_why(e)}") from None
        self.size += len(data)

    def close(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)
