"""The numbers a command is given, checked the same way by every command before any work.

:func:`check_numbers` is the one check: every ``ftlm`` command (run, compare, sweep, study,
bench) hands it its numeric options, and the master hands it the experiment it is about to
run. It refuses, with one line naming the option and the value:

* a value that is not a number, not finite, not positive where it must be (stop time,
  step size, timeout, settling band), not a whole number >= 1 where it counts something
  (repeats, points, workers) or a seed that is not a whole number >= 0;
* a stop time not after the start time, and a run of more than :data:`MAX_STEPS`
  communication steps (``--step-size 1e-300`` would never end);
* a result estimated above :data:`MAX_OUTPUT_BYTES` (steps x recorded values x bytes per
  value: about 20 per CSV value, 8 in Parquet or in memory; the files of all runs added up,
  in memory the longest run's) unless the command is given ``--force`` (:data:`FORCE_OPTION`,
  the same flag in every command that has one).

Imports nothing of ours but the error type.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .errors import FtlmError

__all__ = ["MAX_STEPS", "MAX_OUTPUT_BYTES", "BYTES_PER_VALUE", "FORCE_OPTION", "Estimate", "check_numbers",
           "add_force_option"]

MAX_STEPS = 10 ** 10              # communication steps per run (at ~10 us per step: more than a day)
MAX_OUTPUT_BYTES = 20 * 10 ** 9   # estimated result size a command writes (or holds) without --force
#: bytes per recorded value: a CSV value is up to 24 characters and a comma, typically about 20
BYTES_PER_VALUE = {"csv": 20, "parquet": 8, "memory": 8}
FORCE_OPTION = "--force"

# keyword -> (command-line option, what it is, rule)
_RULES = {
    "start_time": ("--start-time", "start time", "finite"),
    "stop_time": ("--stop-time", "stop time", "time"),
    "step_size": ("--step-size", "step size", "positive"),
    "step_sizes": ("--step-sizes", "step size", "positive"),
    "timeout": ("--timeout", "timeout", "positive"),
    "band_deg": ("--band-deg", "settling band", "positive"),
    "repeats": ("--repeats", "repeats", "count"),
    "points": ("--points", "points", "count"),
    "workers": ("--workers", "workers", "count"),
    "seed": ("--seed", "seed", "seed"),
}


@dataclass(frozen=True)
class Estimate:
    """What the checked numbers amount to: steps of the longest run, steps of all runs, bytes."""

    steps: int = 0
    total_steps: int = 0
    output_bytes: int = 0


def _text(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} bytes"


def _checked(key: str, value, labelled: bool):
    option, what, rule = _RULES[key]
    where = f"{option} {_text(value)}: " if labelled else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise FtlmError(f"{where}{what} {value!r} is not a number")
    if rule in ("count", "seed"):
        if isinstance(value, float):
            if not (math.isfinite(value) and value.is_integer()):
                raise FtlmError(f"{where}{what} must be a whole number, got {_text(value)}")
            value = int(value)
        value = int(value)
        least = 1 if rule == "count" else 0
        if value < least:
            raise FtlmError(f"{where}{what} must be a whole number >= {least}, got {value}")
        return value
    try:
        value = float(value)
    except OverflowError:   # an int beyond a double's range
        raise FtlmError(f"{where}{what} {_text(value)} must be a finite number") from None
    if not math.isfinite(value):
        raise FtlmError(f"{where}{what} {_text(value)} must be a finite number")
    if rule == "positive" and not value > 0:
        raise FtlmError(f"{where}{what} must be a positive number, got {_text(value)}")
    return value


def check_numbers(*, labelled: bool = True, runs: int = 1, values_per_step: int = 0, output_format: str = "csv",
                  force: bool | None = False, **values) -> Estimate:
    """Check the numeric options in ``values`` (keywords of ``_RULES``: ``stop_time=``,
    ``step_size=``, ``step_sizes=[...]``, ``repeats=``, ...; None means not given); FtlmError
    with one line naming the first bad option and its value.

    With a start and a stop time and step sizes, also the step count of
    each run (at most MAX_STEPS) and, with ``values_per_step`` (recorded values per step,
    the time included), the result's estimated size: ``runs`` runs per step size, in
    ``output_format`` ("csv", "parquet" or "memory"); above MAX_OUTPUT_BYTES refused unless
    ``force`` (None: the command has no --force, and the message offers none).
    ``labelled=False``: messages without the option's name (numbers that come from an SSP or
    a spec, not from the command line).
    """
    unknown = sorted(set(values) - set(_RULES))
    if unknown:
        raise TypeError(f"check_numbers: unknown option(s) {', '.join(unknown)}")
    checked = {}
    for key, value in values.items():
        if value is None:
            continue
        if key == "step_sizes":
            checked[key] = [_checked(key, v, labelled) for v in value]
            if not checked[key]:
                raise FtlmError(f"{_RULES[key][0]}: no step size given")
        else:
            checked[key] = _checked(key, value, labelled)
    stop = checked.get("stop_time")
    steps_of = [("step_size", h) for h in [checked.get("step_size")] if h is not None]
    steps_of += [("step_sizes", h) for h in checked.get("step_sizes", ())]
    if stop is None:
        return Estimate()
    start = checked.get("start_time")
    if start is None:   # not known yet (ftlm run: the SSP's); the master checks again with it
        return Estimate()
    if not stop > start:
        where = f"{_RULES['stop_time'][0]} {_text(values['stop_time'])}: " if labelled else ""
        raise FtlmError(f"{where}stop time {stop!r} must be greater than the start time {start!r}")
    span = stop - start
    longest = total = 0
    for key, h in steps_of:
        steps = span / h   # inf when span overflowed or h is subnormal
        if not math.isfinite(span) or not math.isfinite(steps) or steps > MAX_STEPS:
            where = f"{_RULES[key][0]} {_text(h)}: " if labelled else ""
            raise FtlmError(f"{where}step size {h!r} s over {span:g} s is {steps:.3g} steps, more than "
                            f"{MAX_STEPS:.0e}: choose a larger step size or a shorter run")
        n = max(1, math.ceil(steps - 1e-9))
        longest, total = max(longest, n), total + n * max(1, int(runs))
    # files add up (every run writes its own); in memory each run holds its own result only
    memory = output_format == "memory"
    size = (longest if memory else total) * int(values_per_step) * BYTES_PER_VALUE[output_format]
    if size > MAX_OUTPUT_BYTES and not force:
        override = f", or give {FORCE_OPTION} to run anyway" if force is not None else ""
        if memory:
            raise FtlmError(f"a run would hold about {_size(size)} in memory ({longest} steps x {values_per_step} "
                            f"values), more than the limit of {_size(MAX_OUTPUT_BYTES)}: choose a larger step "
                            f"size or a shorter run{override}")
        raise FtlmError(f"the result would be about {_size(size)} written ({output_format}): {total} steps x "
                        f"{values_per_step} values, more than the limit of {_size(MAX_OUTPUT_BYTES)}: choose a "
                        f"larger step size, a shorter run or fewer signals{override}")
    return Estimate(steps=longest, total_steps=total, output_bytes=size)


def add_force_option(parser) -> None:
    """The one ``--force`` flag of every command that runs simulations."""
    parser.add_argument(FORCE_OPTION, action="store_true",
                        help=f"run even when the result is estimated above {_size(MAX_OUTPUT_BYTES)} "
                             "(docs/reliability.md)")
