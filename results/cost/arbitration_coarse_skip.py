"""The keyframe hybrid's arbitrations (an unsure proposal: the wide matcher matches the pair too, the answer the scans
agree with more stays): would the wide matcher's coarse stage alone do, where its basin lies near the hybrid's answer?
Per arbitration: the coarse stage's distance from the answer so far, and whether the wide answer fixed a failed step
(> 0.2 m or 5 deg from the reference) or broke a good one; then, per threshold, how many fine stages skipping them
where the coarse basin lies within it would save, and how many fixes it would lose.

python results/cost/arbitration_coarse_skip.py DATA
"""
import sys

import numpy as np

from baselines.methods import hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

seqs = load_sequences([sys.argv[1]], "test")
est = hybrid("pretrained", preset="keyframe-wide", pipeline=False)
arbitrate = est._arbitrate
rows = []


def off(truth, pose):
    e = se2.relative(truth, np.asarray(pose, np.float64))
    return bool(np.hypot(e[0], e[1]) > 0.2 or np.degrees(abs(se2.wrap_angle(e[2]))) > 5.0)


def recording(seq, i, j, n, poses, cov, ok):
    before, had = poses[n].copy(), bool(ok[n])
    basin = est.fallback.basin(seq, i, j, before if had else None)
    took = arbitrate(seq, i, j, n, poses, cov, ok)
    truth = se2.relative(seq.poses[i], seq.poses[j])
    d = se2.relative(before, basin.pose) if basin.ok else np.full(3, np.inf)
    rows.append((np.hypot(d[0], d[1]), np.degrees(abs(se2.wrap_angle(d[2]))), took, off(truth, before),
                 off(truth, poses[n]), had))
    return took


est._arbitrate = recording
evaluate(est, seqs, progress=False)
r = np.array(rows, float)
fixed, broke = (r[:, 3] == 1) & (r[:, 4] == 0), (r[:, 3] == 0) & (r[:, 4] == 1)
print(f"{sys.argv[1]}: {len(r)} arbitrations, {int(r[:, 2].sum())} took the wide answer, {int(fixed.sum())} fixed a "
      f"failed step, {int(broke.sum())} broke a good one")
for lin, ang in [(0.05, 1.0), (0.1, 1.0), (0.1, 2.0), (0.15, 3.0), (0.2, 5.0)]:
    near = (r[:, 0] <= lin) & (r[:, 1] <= ang) & (r[:, 5] == 1)
    print(f"  coarse basin within {lin} m / {ang} deg: {int(near.sum())} fine stages saved, {int((near & fixed).sum())} "
          f"fixes lost, {int((near & broke).sum())} breaks avoided; {int((near & (r[:, 2] == 1)).sum())} of the skipped "
          "had taken the wide answer (the same basin, refined)")
