"""Deterministic zip archives: the one writer of every FMU and SSP we build.

The same members give the same bytes on every machine and every day: the
entries are written in the order given (callers sort where no order is
prescribed), every entry gets the same timestamp and fixed permissions, and
nothing of the file system (owner, mtime, extra fields) reaches the archive.
The timestamp is ``SOURCE_DATE_EPOCH`` when it is set (the reproducible-builds
convention), else a fixed date. The archive is written to a temporary file
beside the target and renamed into place (ftlm_io.atomic), so a failure
never leaves a half-written package.
"""
from __future__ import annotations

import os
import time
import zipfile
from pathlib import Path

from .atomic import replacing

__all__ = ["FIXED_DATE", "build_date", "source_date_epoch", "write_zip"]

FIXED_DATE = (2020, 1, 1, 0, 0, 0)
_ZIP_EARLIEST = (1980, 1, 1, 0, 0, 0)  # the zip format cannot store earlier dates


def source_date_epoch() -> int | None:
    """``SOURCE_DATE_EPOCH`` as an integer, or None when it is unset or empty.
    A value that is not an integer is refused (a typo must not silently fall
    back to an unreproducible build)."""
    text = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    if not text:
        return None
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"SOURCE_DATE_EPOCH={text!r} is not an integer number of seconds") from None
    if value < 0:
        raise ValueError(f"SOURCE_DATE_EPOCH={text!r} is negative")
    return value


def build_date() -> tuple[int, int, int, int, int, int]:
    """The timestamp of every archive entry: SOURCE_DATE_EPOCH (UTC), else :data:`FIXED_DATE`."""
    epoch = source_date_epoch()
    if epoch is None:
        return FIXED_DATE
    return max(tuple(time.gmtime(epoch)[:6]), _ZIP_EARLIEST)


def write_zip(out_path, members: dict[str, bytes], executable=lambda name: False, inputs=()) -> Path:
    """Write ``members`` (archive name -> bytes, in that order) to ``out_path``;
    ``executable(name)`` marks the entries that get mode 755 (shared libraries),
    the others get 644; ``out_path`` may not be one of ``inputs`` (the files the caller read).
    Returns the path."""
    out_path = Path(out_path)
    date = build_date()
    # ftlm_io.atomic: an exclusive temporary file beside the target renamed into place, under
    # the target's lock; it gets the permissions of any new file (0666 minus the umask)
    with replacing(out_path, inputs, what="archive") as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for name, data in members.items():
                info = zipfile.ZipInfo(name, date_time=date)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.create_system = 3  # Unix, whatever the host: the mode bits below mean the same everywhere
                info.external_attr = (0o755 if executable(name) else 0o644) << 16
                zf.writestr(info, data)
    return out_path
