"""The keyframe hybrid that `gridodom odometry --method hybrid` runs (`keyframe-wide`) on a log's held-out last 30 %,
with the shipped network and with networks `gridodom adapt` wrote (a checkpoint whose `proposers` record names an
adapted coarse network runs behind it), beside the wide matcher: failed steps and seg10.

python results/adapt/hybrid_holdout.py LOG NAME=CHECKPOINT ...
"""

import sys

from data_tools.readers import read_input
from gridodom.commands.adapt import split_holdout
from gridodom.commands.odometry import build_method
from gridodom.evaluation import evaluate

log, *named = sys.argv[1:]
_, rest = split_holdout(read_input(log), 0.3)
rows = [("shipped", "pretrained"), *(tuple(n.split("=", 1)) for n in named), ("csm-wide", None)]
for name, ckpt in rows:
    est = build_method("csm-wide") if ckpt is None else build_method("hybrid", ckpt, sparse=True)
    s = evaluate(est, rest, progress=False).summary
    print(f"{log} last 30 %: {name}: failed {round(s['fail_rate'] * s['steps'])} of {s['steps']}, "
          f"seg10 {s['seg10_trans_pct']:.2f} %", flush=True)
