"""Prototype analysis, not in the package: where the keyframe hybrid fails (results/universal-network).

    python results/universal-network/prototypes/hybrid_failures.py LOG

Reads the comparison's estimates (runs/compare/LOG/{hybrid-universal-wide, gridnet-universal-search,
csm-bnb-wide}/estimates) and splits the hybrid's failed steps (flagged, > 0.2 m or > 5 deg off) by whether
the network alone and the wide matcher got them right.
"""
import glob
import sys

import numpy as np

from gridodom import se2

log = sys.argv[1]
runs = {m: np.load(glob.glob(f"runs/compare/{log}/{m}/estimates/*.npz")[0])
        for m in ("hybrid-universal-wide", "gridnet-universal-search", "csm-bnb-wide")}
truth = se2.relative_steps(runs["hybrid-universal-wide"]["ref_poses"])


def failed(run) -> np.ndarray:
    e = se2.relative(truth, run["est_rel"])
    return run["flagged"] | (np.hypot(e[:, 0], e[:, 1]) > 0.2) | (np.degrees(np.abs(e[:, 2])) > 5.0)


hyb, net, wide = (failed(runs[m]) for m in runs)
print(f"{log}: {len(truth)} steps; failed: hybrid {hyb.sum()}, network {net.sum()}, csm-bnb-wide {wide.sum()}")
print(f"  hybrid failed where the network was right: {(hyb & ~net).sum()} (wide right too: {(hyb & ~net & ~wide).sum()})")
print(f"  hybrid failed where the network failed too: {(hyb & net).sum()} (wide right: {(hyb & net & ~wide).sum()})")
both = hyb & net & ~wide
length = np.hypot(*runs["gridnet-universal-search"]["est_rel"][both, :2].T) / np.hypot(*truth[both, :2].T)
print(f"  of those the network's length over the true length: median {np.median(length):.2f}")
for n in np.flatnonzero(hyb):
    t = truth[n]
    print(f"  step {n}: true {t[0]:.2f} m, {t[1]:.2f} m, {np.degrees(t[2]):.1f} deg; network "
          f"{'failed' if net[n] else 'right'}, wide {'failed' if wide[n] else 'right'}")
