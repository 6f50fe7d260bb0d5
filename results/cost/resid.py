"""How much passes 2 and 3 of the shipped network still move a 10 Hz pair (the residuals of the hybrid's own 3
passes). python results/cost/resid.py DATA SPLIT"""
import sys

import numpy as np
import torch

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.odometer import NetworkEstimator

torch.set_num_threads(2)
seqs = load_sequences([sys.argv[1]], sys.argv[2])
est = NetworkEstimator.from_checkpoint("pretrained", precision="auto", passes=3, proposer_passes=0, keyframe_m=0.0)
allres = {1: [], 2: []}
for s in seqs:
    n = min(len(s.ranges) - 1, 600)
    r0, a0, r1, a1 = s.ranges[:n], s.angles[:n], s.ranges[1:n + 1], s.angles[1:n + 1]
    poses, _ = est._pass(r0, a0, r1, a1)
    for k in (1, 2):
        res, _ = est._pass(r0, a0, r1, a1, poses)
        poses = se2.compose(res, poses)
        allres[k].append(res)
for k in (1, 2):
    r = np.concatenate(allres[k])
    t = np.hypot(r[:, 0], r[:, 1]) * 100
    d = np.degrees(np.abs(r[:, 2]))
    print(f"{sys.argv[1]} pass {k + 1} residual: cm p50 {np.median(t):.2f} p90 {np.percentile(t, 90):.2f} p99 {np.percentile(t, 99):.2f}; deg p50 {np.median(d):.3f} p90 {np.percentile(d, 90):.3f}; "
          f"share < 1 cm & 0.2 deg {np.mean((t < 1) & (d < 0.2)):.2f}, < 2 cm & 0.5 deg {np.mean((t < 2) & (d < 0.5)):.2f}")
