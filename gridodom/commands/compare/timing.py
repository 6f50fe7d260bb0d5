"""Time per pair of a benchmark's rows measured taking turns, so that the rows' times compare.

A comparison runs its rows one after another over minutes to hours, and on a shared or throttled machine the
same code can run twice as fast in one minute as in the next: a row's time then says as much about when it ran
as about the method (and a row whose estimates were reused from an earlier run was timed on another day). So,
after a benchmark's rows have run, each row is timed again in ``rounds`` rounds, the rows taking turns in an
order that rotates from round to round, all of them on the same pairs in a round: a block of ``MAX_PAIRS``
consecutive pairs (at the benchmark's skip), the rounds' blocks spread evenly over the benchmark's sequences
laid end to end (a matcher's time per pair changes several-fold from one part of a sequence, or one
sequence, to another). A row's figure is its time over the rounds' pairs: the same pairs for every row, so
the rows compare, and spread over the benchmark, so it stands for it. A row that would take longer than
``max_turn_s`` a turn by its run's time estimates only the first pairs of each block that fit (at least
``MIN_PAIRS``). One round at the first sequence's start, of a few pairs, warms every row up (numba's kernels,
the network's first call) and is not counted. Every turn runs at the process's CPU count in threads (the
run's thread tuner follows the load; taking turns, the rows share it). A turn that raises leaves the row
without this figure; the comparison goes on. (A method that pays for per-sequence work on a sequence's first call,
``per_sequence_setup``, is left out by the comparison: a turn would time it without that work.)
"""

from __future__ import annotations

import logging
import math
import time

from gridodom.evaluation import select_indices
from gridodom.interrupt import check as check_interrupt
from gridodom.threads import cpu_cores, set_cpu_threads

__all__ = ["MIN_PAIRS", "MAX_PAIRS", "WARMUP_PAIRS", "turn_pairs", "block_starts", "time_in_turns"]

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


def block_starts(lengths: list[int], rounds: int) -> list[tuple[int, int]]:
    """(sequence, first pair) of each round's block: ``rounds`` blocks of ``MAX_PAIRS`` pairs centred at evenly
    spaced points of the sequences' pairs (``lengths``) laid end to end, each kept inside its sequence."""
    total = sum(lengths)
    out = []
    for k in range(rounds):
        g = int((k + 0.5) * total / rounds)  # the block's centre, counted over all sequences
        q = 0
        while q + 1 < len(lengths) and g >= lengths[q]:
            g -= lengths[q]
            q += 1
        out.append((q, max(0, min(g - MAX_PAIRS // 2, lengths[q] - MAX_PAIRS))))
    return out


def time_in_turns(entries, seqs, skip: int, rounds: int, max_turn_s: float, progress: bool = True) -> dict[str, dict]:
    """``entries``: (name, estimator, run ms per pair, max steps a sequence or None) of a benchmark's rows;
    ``seqs``: its sequences. Returns name -> {"ms_per_pair": time over the rounds' pairs, "pairs": pairs a turn,
    "rounds": rounds counted}, for the rows whose every turn ran."""
    if rounds < 1 or not entries or not seqs:
        return {}
    pairs = []
    for seq in seqs:
        idx = select_indices(len(seq), skip)
        pairs.append((idx[:-1], idx[1:]))
    starts = [(0, 0)] + block_starts([len(p) for p, _ in pairs], rounds)  # round 0 warms up
    plan = []
    for name, est, ms, steps in entries:
        shortest = min(len(p) if steps is None else min(len(p), int(steps)) for p, _ in pairs)
        plan.append((name, est, turn_pairs(ms, max_turn_s, max(shortest, 1)), steps))
    spent: dict[str, list[tuple[float, int]]] = {name: [] for name, *_ in plan}
    broken: set[str] = set()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=(rounds + 1) * len(plan), desc="timing in turns", unit="turn", leave=False)
    set_cpu_threads(cpu_cores())
    try:
        for r, (q, first) in enumerate(starts):
            order = plan[r % len(plan):] + plan[: r % len(plan)]
            prev, cur = pairs[q]
            for name, est, n, steps in order:
                if name in broken:
                    continue
                available = len(prev) if steps is None else min(len(prev), int(steps))
                k = min(n, WARMUP_PAIRS, available) if r == 0 else min(n, available)
                s = max(0, min(first, available - k))  # a row capped at its first steps stays within them
                try:
                    t0 = time.perf_counter()
                    est.estimate(seqs[q], prev[s:s + k], cur[s:s + k])
                    dt = time.perf_counter() - t0
                except Exception as e:  # noqa: BLE001 - a row without this figure, not a stopped comparison
                    logger.warning(f"{name}: timing in turns failed ({type(e).__name__}: {e}); its run's time stays")
                    broken.add(name)
                else:
                    if r > 0 and k > 0:
                        spent[name].append((dt, k))
                check_interrupt()
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    out = {}
    for name, _, n, _ in plan:
        t = spent[name]
        if name in broken or len(t) < rounds:
            continue
        out[name] = {"ms_per_pair": 1e3 * sum(dt for dt, _ in t) / sum(k for _, k in t), "pairs": n, "rounds": len(t)}
    return out
