"""Time per pair of a benchmark's rows measured taking turns, so that the rows' times compare.

A comparison runs its rows one after another over minutes to hours, and on a shared or throttled machine the
same code can run twice as fast in one minute as in the next: a row's time then says as much about when it ran
as about the method (and a row whose estimates were reused from an earlier run was timed on another day). So,
after a benchmark's rows have run, each row is timed again in ``rounds`` rounds, the rows taking turns in an
order that rotates from round to round, all of them on the same pairs in a round: ``MAX_PAIRS`` consecutive
pairs of the benchmark's first sequence (at its skip), from a point that moves through the sequence from round
to round (a sequence's first pairs can be cheaper or dearer than the rest). A row's figure is the median over
the rounds of its time per pair. A row that would take longer than ``max_turn_s`` a turn by its run's time
estimates only the first pairs of the round's block that fit (at least ``MIN_PAIRS``): the slowest rows time
fewer pairs than the others. One round at the sequence's start, of a few pairs, warms every row up (numba's
kernels, the network's first call) and is not counted. Every turn runs at the process's CPU count in threads
(the run's thread tuner follows the load; taking turns, the rows share it). A turn that raises leaves the row
without this figure; the comparison goes on.
"""

from __future__ import annotations

import logging
import math
import statistics
import time

from gridodom.evaluation import select_indices
from gridodom.interrupt import check as check_interrupt
from gridodom.threads import cpu_cores, set_cpu_threads

__all__ = ["MIN_PAIRS", "MAX_PAIRS", "turn_pairs", "time_in_turns"]

logger = logging.getLogger(__name__)

MIN_PAIRS = 4  # pairs a turn at least (a method slower than a second a pair)
MAX_PAIRS = 256  # pairs a round's block: the evaluation's largest batch
WARMUP_PAIRS = 16  # pairs of the uncounted first round


def turn_pairs(ms_per_pair, max_turn_s: float, available: int) -> int:
    """Pairs a row estimates in one turn: ``MAX_PAIRS``, or fewer where that would take longer than
    ``max_turn_s`` at its run's ``ms_per_pair`` (unknown: the fewest), at least ``MIN_PAIRS``, at most the
    ``available`` pairs."""
    if ms_per_pair is None or not math.isfinite(ms_per_pair) or ms_per_pair <= 0:
        n = MIN_PAIRS
    else:
        n = int(1e3 * max_turn_s / ms_per_pair)
    return max(1, min(max(n, MIN_PAIRS), MAX_PAIRS, available))


def time_in_turns(entries, seq, skip: int, rounds: int, max_turn_s: float, progress: bool = True) -> dict[str, dict]:
    """``entries``: (name, estimator, run ms per pair, max steps or None) of a benchmark's rows; ``seq``: the
    sequence whose first pairs every row estimates. Returns name -> {"ms_per_pair": median over the rounds,
    "pairs": pairs a turn, "rounds": rounds counted, "spread": (max - min) / median of the rounds}, for the rows
    whose every turn ran."""
    if rounds < 1 or not entries:
        return {}
    idx = select_indices(len(seq), skip)
    prev, cur = idx[:-1], idx[1:]
    plan = []
    for name, est, ms, steps in entries:
        available = len(prev) if steps is None else min(len(prev), int(steps))
        plan.append((name, est, turn_pairs(ms, max_turn_s, available), available))
    # where each round's pairs start: round 0 (the warm-up) at the start, the counted ones spread evenly
    span = max(len(prev) - MAX_PAIRS, 0)
    starts = [0] + [round(k * span / max(rounds - 1, 1)) for k in range(rounds)]
    times: dict[str, list[float]] = {name: [] for name, *_ in plan}
    broken: set[str] = set()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=(rounds + 1) * len(plan), desc=f"timing in turns ({seq.name})", unit="turn", leave=False)
    set_cpu_threads(cpu_cores())
    try:
        for r in range(rounds + 1):  # round 0 warms up
            order = plan[r % len(plan):] + plan[: r % len(plan)]
            for name, est, n, available in order:
                if name not in broken:
                    k = min(n, WARMUP_PAIRS) if r == 0 else n
                    s = min(starts[r], available - k)  # a row capped at its first steps stays within them
                    try:
                        t0 = time.perf_counter()
                        est.estimate(seq, prev[s:s + k], cur[s:s + k])
                        dt = time.perf_counter() - t0
                    except Exception as e:  # noqa: BLE001 - a row without this figure, not a stopped comparison
                        logger.warning(f"{name}: timing in turns failed ({type(e).__name__}: {e}); its run's time stays")
                        broken.add(name)
                    else:
                        if r > 0:
                            times[name].append(1e3 * dt / k)
                check_interrupt()
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    out = {}
    for name, _, n, _ in plan:
        t = times[name]
        if name in broken or len(t) < rounds:
            continue
        med = statistics.median(t)
        out[name] = {"ms_per_pair": med, "pairs": n, "rounds": len(t),
                     "spread": (max(t) - min(t)) / med if med > 0 else float("nan")}
    return out

