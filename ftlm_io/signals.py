"""SIGTERM handled like Ctrl-C: a ``kill`` of ``ftlm`` cleans up as Ctrl-C does.

:func:`terminate_as_interrupt` makes SIGTERM raise :class:`Terminated`, a
``KeyboardInterrupt``, so every ``finally``/``except KeyboardInterrupt`` that
cleans up after Ctrl-C (partial CSV closed and kept, extraction folders removed,
sweep workers stopped, locks released) does the same after SIGTERM; the command
then exits with 143 (128 + 15) instead of 130. The master defers both signals to
a safe point between FMI calls while it steps (ftlm_cosim.master).

Imports nothing of ours.
"""
from __future__ import annotations

import signal

__all__ = ["Terminated", "terminate_as_interrupt", "raise_terminated", "EXIT_CODES"]

EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived (raised where the signal lands, like KeyboardInterrupt)."""

    signum = signal.SIGTERM


def raise_terminated(signum, frame):
    raise Terminated()


def terminate_as_interrupt() -> None:
    """Install :func:`raise_terminated` for SIGTERM (main thread only, like every handler)."""
    signal.signal(signal.SIGTERM, raise_terminated)
