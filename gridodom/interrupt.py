"""SIGTERM and SIGINT as an orderly stop: the run keeps what it has, says how to go on, exits non-zero.

Two ways to stop, for two kinds of loop:

- ``graceful_stop(mode="flag")`` (training): the first signal only sets
  ``requested``; the loop checks it between steps, writes its checkpoint and
  raises ``Interrupted``, so the saved state is that of a whole step. A
  second signal raises at once.
- ``graceful_stop(mode="raise")`` (evaluations, the comparison): the signal
  raises ``Interrupted`` where the main thread is, as Ctrl-C does; what was
  finished is already on disk (estimates are written as each sequence ends).

``Interrupted`` derives from ``KeyboardInterrupt`` so that the ``except
Exception`` of an evaluation that counts failed steps never swallows it;
``gridodom.cli.run_main`` turns it into its message and exit code 128 + signal.

A raise can still be lost: Python runs the handler wherever the main thread
next executes Python code, and when that is inside a numba kernel's call back
into Python (``numba.core.serialize._numba_unpickle``, e.g. from the CSM's
branch and bound) numba drops the exception. So the handler also records the
signal, and loops that run such kernels call ``check()`` between their steps
(the evaluation does, after each batch and each sequence).
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["Interrupted", "StopRequest", "check", "graceful_stop"]

SIGNALS = (signal.SIGTERM, signal.SIGINT)
_ACTIVE: list[StopRequest] = []  # the graceful_stop blocks entered, innermost last


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal; ``message`` says what was kept and how to go on."""

    def __init__(self, signum: int, message: str = ""):
        super().__init__(message)
        self.signum = int(signum)
        self.message = message

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    def __str__(self) -> str:
        name = signal.Signals(self.signum).name
        return f"stopped by {name}" + (f": {self.message}" if self.message else "")


class StopRequest:
    """What the handler saw: ``requested`` is the first signal's number, or 0."""

    def __init__(self, mode: str):
        self.mode = mode
        self.requested = 0

    def __bool__(self) -> bool:
        return bool(self.requested)

    def handle(self, signum, frame) -> None:
        first = not self.requested
        if first:
            self.requested = signum  # kept even if the raise below is lost (see the module's note)
        if self.mode == "raise" or not first:
            raise Interrupted(signum)

    def raise_if_requested(self, message: str = "") -> None:
        if self.requested:
            raise Interrupted(self.requested, message)


@contextmanager
def graceful_stop(mode: str = "raise"):
    """Handle SIGTERM and SIGINT inside the block (main thread only; elsewhere a no-op)."""
    if mode not in ("raise", "flag"):
        raise ValueError(f"graceful_stop: mode must be raise or flag, got {mode!r}")
    stop = StopRequest(mode)
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    for s in SIGNALS:
        signal.signal(s, stop.handle)
    _ACTIVE.append(stop)
    try:
        yield stop
    finally:
        _ACTIVE.remove(stop)
        for s, h in previous.items():
            signal.signal(s, h)


def check(message: str = "") -> None:
    """Raise ``Interrupted`` if a ``graceful_stop("raise")`` block has seen a signal whose raise was lost.

    (A ``"flag"`` block's request is left to its own loop, which stops at a whole step.)"""
    for stop in _ACTIVE:
        if stop.mode == "raise":
            stop.raise_if_requested(message)
