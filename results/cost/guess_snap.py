"""Keyframe search: the previous step's answer searched from the nearest node of a lattice (``GUESS_SNAP_M`` /
``GUESS_SNAP_DEG``) against the answer as it is ('exact'). python results/cost/guess_snap.py DATA ROW...,
ROW: 'exact' or M/DEG (e.g. 0.02/1)."""

import os
import sys
import warnings

import gridodom.odometer as od
from baselines.methods import network
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.speed import count_passes

warnings.simplefilter("ignore")
data = sys.argv[1]
seqs = load_sequences([data], "test")
for row in sys.argv[2:]:
    od.GUESS_SNAP_M, od.GUESS_SNAP_DEG = (1e-12, 1e-12) if row == "exact" else tuple(map(float, row.split("/")))
    est = network("pretrained", preset="keyframe-search", precision="auto")
    seen = count_passes(est)
    s = evaluate(est, seqs, progress=False, threads=2).summary
    print(f"{data} {row}: failed {100 * s['fail_rate']:.2f} % ({round(s['fail_rate'] * s['steps'])}), seg10 "
          f"{s['seg10_trans_pct']:.2f} % / {s['seg10_rot_deg_per_m']:.3f}, {s['ms_per_pair']:.2f} ms/pair, universal "
          f"{seen['rows'] / s['steps']:.2f} + coarse {seen['proposer_rows'] / s['steps']:.1f}; "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
