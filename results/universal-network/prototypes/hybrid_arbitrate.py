"""Prototype what-if, not in the package: the keyframe hybrid asking the scans where its window is wide.

    python results/universal-network/prototypes/hybrid_arbitrate.py LOG

From the comparison's estimates (runs/compare/LOG/{hybrid-universal-wide, gridnet-universal-search,
csm-bnb-wide}/estimates): where the network's covariance opens the hybrid's small window to at least a
threshold, the hybrid's answer and csm-bnb-wide's answer of the same pair are scored by the share of scan
points that agree under them (``gridodom.agreement.scan_agreement``) and the better one is kept. Offline: the
wide matcher's answer is taken from its own row, as the hybrid's fallback (the same matcher) would give it.
"""
import glob
import sys

import numpy as np
import yaml

from baselines.methods import factory
from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.cli import load_sequences

log = sys.argv[1]
runs = {m: np.load(glob.glob(f"runs/compare/{log}/{m}/estimates/*.npz")[0])
        for m in ("hybrid-universal-wide", "gridnet-universal-search", "csm-bnb-wide")}
hyb, net, wide = runs.values()
truth = se2.relative_steps(hyb["ref_poses"])
seq = load_sequences([f"data/carmen/{log}"], "test")[0]
assert len(seq.ranges) == len(truth) + 1, "the comparison's run covers the whole log, skip 1"
row = next(m for m in yaml.safe_load(open("configs/benchmark.yaml"))["methods"] if m["name"] == "hybrid-universal-wide")
window, _ = factory("hybrid")(**{**row["args"], "checkpoint": "pretrained"}).windows(net["cov"])
r0, a0, r1, a1 = seq.ranges[:-1], seq.angles[:-1], seq.ranges[1:], seq.angles[1:]
agree = scan_agreement(r0, a0, r1, a1, np.stack([hyb["est_rel"], wide["est_rel"]]))


def failed(est, flagged) -> int:
    e = se2.relative(truth, est)
    return int(np.sum(flagged | (np.hypot(e[:, 0], e[:, 1]) > 0.2) | (np.degrees(np.abs(e[:, 2])) > 5.0)))


print(f"{log}: hybrid {failed(hyb['est_rel'], hyb['flagged'])} failed, csm-bnb-wide "
      f"{failed(wide['est_rel'], wide['flagged'])}, of {len(truth)} steps")
for thr in (0.3, 0.25, 0.2, 0.15, 0.0):
    swap = (window >= thr - 1e-9) & (agree[1] > agree[0]) & ~wide["flagged"]
    est = np.where(swap[:, None], wide["est_rel"], hyb["est_rel"])
    print(f"  window >= {thr} m: {int(np.sum(window >= thr - 1e-9))} asked, {int(swap.sum())} swapped, "
          f"{failed(est, np.where(swap, wide['flagged'], hyb['flagged']))} failed")
