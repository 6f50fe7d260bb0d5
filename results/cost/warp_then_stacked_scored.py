"""The two designs chained, the stacked network also choosing: the warped network's keyframe search (its fixed
starts, without the previous-step start), its KEEP best-scored answers per pair refined by PASSES stacked passes
and scored by the stacked network (backward check, covariance, the scans' agreement), the best kept.
python results/cost/warp_then_stacked_scored.py WARPED STACKED LOG KEEP PASSES

Prints the failed steps (off by > 0.2 m or > 5 deg from the reference; read only to score) and ms a pair on LOG's
test split (a data set folder under data/carmen). CPU named first; threads fixed at 2."""
import sys
import time

import numpy as np
import torch

from gridodom import se2
from gridodom.io import load_dataset
from gridodom.metrics import failed_steps
from gridodom.odometer import NetworkEstimator
from gridodom.presets import network_preset
from gridodom.report import machine_info
from gridodom.search import SearchOptions

torch.set_num_threads(2)
warped, stacked, log, keep, passes = sys.argv[1:]
keep, passes = int(keep), int(passes)
ds = load_dataset(f"data/carmen/{log}")
seq = ds.load(ds.names("test")[0])
n = len(seq.ranges) - 1
truth = se2.relative_steps(seq.poses)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}), 2 threads; {log}: {n} pairs; keep {keep}, {passes} passes")
opts = SearchOptions.from_dict({**network_preset("keyframe-search"), "motion_start": False, "motion_weight": 0.0})
search = NetworkEstimator.from_checkpoint(warped, search=opts)
score = NetworkEstimator.from_checkpoint(stacked, search=opts)


def chained(r0, a0, r1, a1):
    poses, _, sc = search._searched(r0, a0, r1, a1)  # (K, M, 3) answers and their scores
    order = np.argsort(sc, axis=0, kind="stable")[:keep]
    cols = np.arange(len(r0))
    best, best_sc = None, None
    for k in order:
        p, c = score.refine_pairs(r0, a0, r1, a1, poses[k, cols], passes)
        fb, ld, agree = score._score_parts(r0, a0, r1, a1, p, c)
        s = np.where(np.isfinite(fb + ld), fb + ld - score.agree_weight * agree, np.inf)
        if best is None:
            best, best_sc = p, s
        else:
            better = s < best_sc
            best[better], best_sc[better] = p[better], s[better]
    return best


r, a = seq.ranges, seq.angles
chained(r[:8], a[:8], r[1:9], a[1:9])  # warm-up
t0 = time.perf_counter()
got = np.concatenate([chained(r[k:min(k + 32, n)], a[k:min(k + 32, n)], r[k + 1:min(k + 33, n + 1)],
                              a[k + 1:min(k + 33, n + 1)]) for k in range(0, n, 32)])
ms = (time.perf_counter() - t0) / n * 1e3
e = se2.relative(truth, got)
fail = int(np.sum(failed_steps(e)))
print(f"chained, stacked scoring: failed {fail} of {n}, {ms:.2f} ms a pair")
