"""Keyframe logs: the coarse network's passes from every start screen the search, the universal network picks and
finishes (``SearchOptions.proposer`` with ``starts``). python results/cost/proposer_search.py DATA SPLIT ROUNDS ROW...
ROW: 'base' (the keyframe-search preset as it was before: 10 starts + the previous step's answer, 2 universal passes
each, the 3 best 2 more and 2 backward) or P|K|M|C: P coarse passes from every start, the K best (half log-det of the
coarse covariance minus 50 x the scans' agreement) go on with M universal passes and C universal backward passes
(a trailing 'c', P|K|M|Cc: C coarse backward passes).
The rows run ROUNDS times in turn (times on a shared machine drift: compare a round's rows with each other)."""

import os
import sys

from baselines.methods import network
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.report import machine_info
from gridodom.speed import count_passes

m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
data, split, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
seqs = load_sequences([data], split)
BEFORE = {"passes": 4, "check_passes": 2, "screen_keep": 3, "screen_passes": 2, "proposer_passes": 0}


def options(row: str) -> dict:
    if row == "base":
        return BEFORE
    p, k, mm, c = map(int, row.rstrip("c").split("|"))
    return {"passes": mm, "check_passes": c, "screen_keep": k, "proposer": "pretrained-coarse", "proposer_passes": p,
            "proposer_checks": row.endswith("c")}


for r in range(rounds):
    for row in sys.argv[4:]:
        est = network("pretrained", preset="keyframe-search", precision="auto", **options(row))
        seen = count_passes(est)
        s = evaluate(est, seqs, progress=False, threads=2).summary
        print(f"round {r} {data} {split} {row}: failed {100 * s['fail_rate']:.2f} % ({round(s['fail_rate'] * s['steps'])}), "
              f"seg10 {s['seg10_trans_pct']:.2f} % / {s['seg10_rot_deg_per_m']:.3f} deg/m, {s['ms_per_pair']:.2f} "
              f"ms/pair, universal {seen['rows'] / s['steps']:.1f} + coarse {seen['proposer_rows'] / s['steps']:.1f} "
              f"passes/pair; load {os.getloadavg()[0]:.2f}", flush=True)
