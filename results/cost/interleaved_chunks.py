"""Timing of study rows interleaved finely: the log is cut into chunks of consecutive pairs and every row
estimates each chunk in turn (in a fresh order per chunk), so a machine whose speed drifts from minute to minute
slows all rows alike. Prints each row's ms per pair over all chunks and its ratio to the first row, per pass over
the log, and the failed steps of the whole log (a row keeps its state from chunk to chunk, as in one run).

python results/cost/interleaved_chunks.py CHECKPOINT DATA SPLIT PASSES ROW [ROW ...]   (rows as in lite_study.py)
"""

import os
import random
import sys
import time

import numpy as np
from lite_study import build  # this folder's study runner

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.metrics import failed_steps
from gridodom.report import machine_info
from gridodom.threads import set_cpu_threads

CHUNK = 150  # pairs


def main(checkpoint: str, data: str, split: str, passes: int, rows: list[str]) -> None:
    m = machine_info()
    set_cpu_threads(2)
    print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
    seq = load_sequences([data], split)[0]
    n = len(seq) - 1
    prev, cur = np.arange(n), np.arange(1, n + 1)
    truth = se2.relative_steps(seq.poses)
    built = {row: build(checkpoint, row)[0] for row in rows}
    for est in built.values():  # warm: numba kernels, torch's first calls
        est.estimate(seq, prev[:8], cur[:8])
    rng = random.Random(0)
    for p in range(passes):
        spent = dict.fromkeys(rows, 0.0)
        poses = {row: np.zeros((n, 3)) for row in rows}
        for est in built.values():
            if hasattr(est, "reset_counts"):
                est.reset_counts()
            if hasattr(est, "_sequence"):
                est._sequence = None  # a new run of the log: the hybrid's recent-pair history starts afresh
        for s in range(0, n, CHUNK):
            part = slice(s, min(s + CHUNK, n))
            order = rows[:]
            rng.shuffle(order)
            for row in order:
                t0 = time.perf_counter()
                e = built[row].estimate(seq, prev[part], cur[part])
                spent[row] += time.perf_counter() - t0
                poses[row][part] = np.where(e.ok[:, None], e.poses, 0.0)
        base = spent[rows[0]]
        print(f"pass {p + 1}, load {os.getloadavg()[0]:.2f}:", flush=True)
        for row in rows:
            err = se2.relative(truth, poses[row])
            failed = int(np.sum(failed_steps(err)))
            print(f"  {data} {row}: failed {failed} of {n}, {spent[row] / n * 1e3:.2f} ms/pair, "
                  f"ratio to {rows[0]} {spent[row] / base:.2f}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 6:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:])
