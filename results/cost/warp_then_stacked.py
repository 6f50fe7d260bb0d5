"""The two designs chained: the warped network's keyframe search finds the basin, then a few passes of the stacked
network refine its answers. python results/cost/warp_then_stacked.py WARPED STACKED LOG [PASSES ...]

Prints, on LOG's test split (a data set folder under data/carmen), the failed steps (off by > 0.2 m or > 5 deg from
the reference; the reference is read only to score) and the ms a pair of the search alone and with each number of
stacked passes after it. CPU named first; threads fixed at 2."""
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
warped, stacked, log, *passes = sys.argv[1:]
ds = load_dataset(f"data/carmen/{log}")
seq = ds.load(ds.names("test")[0])
n = len(seq.ranges) - 1
truth = se2.relative_steps(seq.poses)
prev, cur = np.arange(n), np.arange(1, n + 1)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}), 2 threads; {log}: {n} pairs")


def failed(poses):
    e = se2.relative(truth, poses)
    return int(np.sum(failed_steps(e)))


search = NetworkEstimator.from_checkpoint(warped, search=SearchOptions.from_dict(network_preset("keyframe-search")))
refine = NetworkEstimator.from_checkpoint(stacked)
search.estimate(seq, prev[:8], cur[:8])  # warm-up
refine.refine_pairs(seq.ranges[:8], seq.angles[:8], seq.ranges[1:9], seq.angles[1:9], np.zeros((8, 3)), 1)
t0 = time.perf_counter()
found = np.concatenate([search.estimate(seq, prev[k:k + 32], cur[k:k + 32]).poses for k in range(0, n, 32)])
t_search = (time.perf_counter() - t0) / n * 1e3
print(f"warped keyframe-search: failed {failed(found)} of {n}, {t_search:.2f} ms a pair")
for p in map(int, passes):
    t0 = time.perf_counter()
    got = refine.refine_pairs(seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur], found, p)[0]
    t = (time.perf_counter() - t0) / n * 1e3
    print(f"  + {p} stacked pass(es): failed {failed(got)} of {n}, {t_search + t:.2f} ms a pair ({t:.2f} refining)")
