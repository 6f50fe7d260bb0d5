"""How far from the truth a network's refinement converges: intel's first 300 pairs, 4 passes from the reference
step perturbed by a fixed distance and turn (random signs). Reads the reference poses to make the starts: a study
of the networks, not a method. python results/cost/warp_basin.py CHECKPOINT [THREADS]"""
import sys

import numpy as np
import torch

from gridodom import se2
from gridodom.io import load_dataset
from gridodom.odometer import NetworkEstimator

torch.set_num_threads(int(sys.argv[2]) if len(sys.argv) > 2 else 1)
ds = load_dataset("data/carmen/intel")
seq = ds.load(ds.names("test")[0])
n = 300
truth = se2.relative_steps(seq.poses)[:n]
r, a = seq.ranges, seq.angles
est = NetworkEstimator.from_checkpoint(sys.argv[1])
rng = np.random.default_rng(0)
print(sys.argv[1])
for dm, dd in [(0.0, 0.0), (0.1, 5.0), (0.2, 10.0), (0.3, 15.0), (0.3, 25.0)]:
    pert = np.column_stack([rng.choice([-1, 1], (n, 2)) * dm / np.sqrt(2), rng.choice([-1, 1], n) * np.radians(dd)])
    start = se2.compose(pert, truth)
    got, _ = est.refine_pairs(r[:n], a[:n], r[1:n + 1], a[1:n + 1], start, passes=4)
    e = se2.relative(truth, got)
    fail = (np.hypot(e[:, 0], e[:, 1]) > 0.2) | (np.degrees(np.abs(e[:, 2])) > 5)
    print(f"  start off by {dm} m / {dd} deg: 4 passes fail {100 * fail.mean():.1f} %, median error "
          f"{np.median(np.hypot(e[:, 0], e[:, 1])):.3f} m / {np.median(np.degrees(np.abs(e[:, 2]))):.2f} deg")
