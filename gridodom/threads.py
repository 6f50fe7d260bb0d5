"""CPU thread counts for torch and numba, set together, and a tuner that follows the machine's load.

Why together: torch and numba's OpenMP pool share one libgomp, so a numba
parallel kernel sets the OpenMP thread count that torch then uses; setting
torch's count alone does not hold past the next rasterisation.

Why a tuner: OpenMP threads that outnumber the free cores spin against each
other, so on a shared machine the fastest count changes while a run goes on.
``ThreadTuner`` times each candidate count for a few steps, keeps the
fastest, and probes again when the steps of the chosen count get clearly
slower than they were (a neighbour started) or every ``period`` steps (a
neighbour may have stopped). The first probe times the first steps of a run,
which are slow for reasons of their own (allocations, caches, a rasteriser's
first call), and it sometimes keeps one thread on an idle machine: a second
probe follows ``settle`` steps after it.
"""

from __future__ import annotations

import logging
import os
import statistics
import sys
from collections import deque

__all__ = ["set_cpu_threads", "cpu_cores", "ThreadTuner"]

log = logging.getLogger(__name__)


def cpu_cores() -> int:
    """Cores this process may run on (the affinity mask, not the machine's count)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):
        return max(os.cpu_count() or 1, 1)


def set_cpu_threads(n: int) -> int:
    """Use ``n`` threads in torch (where it is loaded: a matcher's run does not import it) and in numba's
    parallel kernels; returns ``n``."""
    import numba

    n = max(int(n), 1)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(n)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    return n


class ThreadTuner:
    """Pick the fastest thread count for a loop of similar steps, and re-pick it when the load changes.

    Call ``begin()`` before a step (it sets and returns the thread count) and
    ``end(seconds)`` after it. A probe runs each candidate for ``probe``
    steps, the first of them discarded (warm-up after a switch), and keeps
    the one with the smallest median. A new probe starts when the median of
    the last ``window`` steps exceeds ``slow_factor`` times the chosen
    count's probe median, or ``period`` steps after the last probe. The
    thread count changes float summation order: exact reproduction needs a
    fixed count.
    """

    def __init__(self, max_threads: int, period: int = 300, probe: int = 4, window: int = 8,
                 slow_factor: float = 1.5, setter=set_cpu_threads, settle: int = 25):
        self.candidates = list(range(1, max(int(max_threads), 1) + 1))
        self.period, self.probe, self.window, self.slow_factor = period, probe, window, slow_factor
        self.settle = settle
        self._setter = setter
        self.best = self.candidates[-1]
        self.reference_s = float("inf")  # median step time of ``best`` in its last probe
        self.probes = 0  # probes run so far (the first one included)
        self._queue: list[int] = []  # thread counts of the probe steps still to run
        self._times: dict[int, list[float]] = {}
        self._recent: deque[float] = deque(maxlen=window)
        self._since_probe = 0
        self._current: int | None = None
        self._step_threads: int | None = None
        self._warmup = False
        self._probing = False
        self._start_probe("start")

    @property
    def threads(self) -> int | None:
        """The thread count in use now (None before the first step)."""
        return self._current

    def begin(self) -> int:
        if self._queue:
            n = self._queue.pop(0)
        else:
            n = self.best
        self._warmup = n != self._current
        self._set(n)
        self._step_threads = n
        return n

    def end(self, seconds: float) -> None:
        n = self._step_threads
        if n is None:
            return
        if self._probing:
            if not self._warmup:
                self._times.setdefault(n, []).append(seconds)
            if not self._queue:
                self._pick()
            return
        self._since_probe += 1
        if not self._warmup:
            self._recent.append(seconds)
        if len(self._recent) == self.window and statistics.median(self._recent) > self.slow_factor * self.reference_s:
            self._start_probe(f"steps slowed to {statistics.median(self._recent):.3g} s "
                              f"from {self.reference_s:.3g} s at {self.best} thread(s)")
        elif self._since_probe >= self.period:
            self._start_probe(f"every {self.period} steps")
        elif self.probes == 1 and self._since_probe >= self.settle:
            self._start_probe(f"{self.settle} steps after the first probe, past the run's first steps")

    def _start_probe(self, why: str) -> None:
        self._probing = len(self.candidates) > 1
        if not self._probing:
            self.reference_s = float("inf")
            return
        self._queue = [n for n in self.candidates for _ in range(self.probe)]
        self._times = {}
        self.probes += 1
        log.debug("thread probe (%s)", why)

    def _pick(self) -> None:
        medians = {n: statistics.median(t) for n, t in self._times.items() if t}
        if medians:
            self.best = min(medians, key=medians.get)
            self.reference_s = medians[self.best]
            log.debug("threads: %s (median step %s)", self.best,
                      ", ".join(f"{n}: {t:.3g} s" for n, t in sorted(medians.items())))
        self._probing = False
        self._times = {}
        self._recent.clear()
        self._since_probe = 0

    def _set(self, n: int) -> None:
        if n != self._current:
            self._setter(n)
            self._current = n
