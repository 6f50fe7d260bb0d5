"""Interleaved timing of study rows: each round runs every row once on the whole log, in a fresh order; the figure
is each row's median over the rounds and the median of its per-round ratio to the first row (the rows of one
round ran minutes apart at most, so a machine whose speed drifts between runs shows in the spread, not in the
ratio). Failed steps are counted on the first round (the runs are deterministic).

python results/cost/interleaved.py CHECKPOINT DATA SPLIT ROUNDS ROW [ROW ...]   (rows as in lite_study.py)
"""

import os
import random
import statistics
import sys

from lite_study import build  # this folder's study runner

from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.report import machine_info


def main(checkpoint: str, data: str, split: str, rounds: int, rows: list[str]) -> None:
    m = machine_info()
    print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
    seqs = load_sequences([data], split)
    built = {row: build(checkpoint, row)[0] for row in rows}
    times: dict[str, list[float]] = {row: [] for row in rows}
    failed = {}
    rng = random.Random(0)
    for r in range(rounds):
        order = rows[:]
        rng.shuffle(order)
        for row in order:
            s = evaluate(built[row], seqs, progress=False, threads=2).summary
            times[row].append(s["ms_per_pair"])
            failed.setdefault(row, (round(s["fail_rate"] * s["steps"]), s["steps"], s["seg10_trans_pct"]))
        print(f"round {r + 1}: " + ", ".join(f"{times[row][-1]:.2f}" for row in rows) + f"; load {os.getloadavg()[0]:.2f}",
              flush=True)
    base = times[rows[0]]
    for row in rows:
        ratio = statistics.median(t / b for t, b in zip(times[row], base))
        f, n, seg = failed[row]
        print(f"{data} {split} {row}: failed {f} of {n}, seg10 {seg:.2f} %, ms/pair median {statistics.median(times[row]):.2f} "
              f"(range {min(times[row]):.2f}-{max(times[row]):.2f}), median ratio to {rows[0]} {ratio:.2f}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 6:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:])
