"""Prototype analysis, not in the package: does a keyframe log's pair hold what tells its step, within a span?

    python results/universal-network/prototypes/matcher_reach.py LOG HALF_M

Runs the wide coarse-to-fine matcher (csm-bnb-wide, as ``gridodom.odometry`` runs it on keyframe logs) on
LOG's test split with every return outside the robot-centred square of +-HALF_M dropped (0: none dropped),
and counts its failed steps (flagged, > 0.2 m or > 5 deg off) against those of the comparison's network row
(runs/compare/LOG/gridnet-universal-search). HALF_M 7.5 is the network's 15 m grid, 22.5 its 45 m context
grid. Writes the evaluation to runs/reach/LOG-HALF_M.
"""
import dataclasses
import glob
import sys

import numpy as np

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.odometry import build_method
from gridodom.report import evaluate_and_write

log, half = sys.argv[1], float(sys.argv[2])
seqs = []
for s in load_sequences([f"data/carmen/{log}"], "test"):
    r = s.ranges.copy()
    if half > 0:
        r[(np.abs(r * np.cos(s.angles)) > half) | (np.abs(r * np.sin(s.angles)) > half)] = np.nan
    seqs.append(dataclasses.replace(s, ranges=r))
ev = evaluate_and_write(build_method("csm-wide", sparse=True), seqs, f"runs/reach/{log}-{half:g}",
                        {"dropped_outside_m": half}, plots=False, progress=False, log=lambda *a: None)


def failed(run) -> np.ndarray:
    e = se2.relative(se2.relative_steps(run["ref_poses"]), run["est_rel"])
    return run["flagged"] | (np.hypot(e[:, 0], e[:, 1]) > 0.2) | (np.degrees(np.abs(e[:, 2])) > 5.0)


wide = failed(np.load(glob.glob(f"runs/reach/{log}-{half:g}/estimates/*.npz")[0]))
net = failed(np.load(glob.glob(f"runs/compare/{log}/gridnet-universal-search/estimates/*.npz")[0]))
s = ev.summary
print(f"{log}, returns within +-{half:g} m (0: all): csm-bnb-wide failed {wide.sum()} of {len(wide)} "
      f"({100 * wide.mean():.1f} %), seg10 {s['seg10_trans_pct']:.2f} % / {s['seg10_rot_deg_per_m']:.3f}; "
      f"the network failed {net.sum()}, {(wide & net).sum()} of them failed here too")
