"""The 10 Hz hybrid's small window searching every heading of the full lattice or every 2nd, and its network's passes:
how many final answers differ from the first row's, seg10, ms a pair (fixed 2 threads).

python results/cost/h10_headings.py DATA SPLIT F:P ...   (F: the small window's angular_step_factor, P: network passes;
2:3 is the hybrid as shipped until 12-25, 1:1 as since)
"""
import os
import sys
import time

import numpy as np

from baselines.methods import hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

data, split, *rows = sys.argv[1:]
seqs = load_sequences([data], split)
base = None
for row in rows:
    f, p = (int(x) for x in row.split(":"))
    est = hybrid("pretrained", name=row, angular_step_factor=f, passes=p)
    t = time.perf_counter()
    ev = evaluate(est, seqs, progress=False, threads=2)
    dt = time.perf_counter() - t
    poses = np.concatenate([r.est_rel for r in ev.results])
    if base is None:
        base = poses
    d = np.abs(poses - base)
    moved = np.mean((np.hypot(d[:, 0], d[:, 1]) > 1e-3) | (np.degrees(d[:, 2]) > 0.01))
    s = ev.summary
    print(f"{os.path.basename(data)} {split} headings 1/{f}, {p} passes: answers moved >1 mm or >0.01 deg from "
          f"{rows[0]}'s {moved:.2%}, seg10 {s['seg10_trans_pct']:.3f} % / {s['seg10_rot_deg_per_m']:.3f} deg/m, "
          f"{1e3 * dt / len(poses):.2f} ms/pair, load {os.getloadavg()[0]:.2f} | "
          + " ".join(f"{r['seg10_trans_pct']:.2f}" for r in ev.rows), flush=True)
