"""Two networks alone on a keyframe log: the coarse network's search finds the basin, the universal network refines
its answer with a few passes. python results/cost/two_networks.py DATA ROW... (ROW: coarse-search-options|refine_passes)"""

import ast
import sys
import time

sys.path.insert(0, "results/cost")
import numpy as np

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.metrics import failed_steps
from gridodom.odometer import NetworkEstimator
from gridodom.presets import network_preset
from gridodom.threads import set_cpu_threads

set_cpu_threads(2)
data = sys.argv[1]
seq = load_sequences([data], "test")[0]
n = len(seq) - 1
prev, cur = np.arange(n), np.arange(1, n + 1)
truth = se2.relative_steps(seq.poses)
fine = NetworkEstimator.from_checkpoint("pretrained", precision="auto", keyframe_m=0.0)


def failed(p):
    e = se2.relative(truth, p)
    return int(np.sum(failed_steps(e)))


for row in sys.argv[2:]:
    opts, _, rp = row.partition("|")
    kw = network_preset("keyframe-search")
    for o in filter(None, opts.split(";")):
        k, _, v = o.partition("=")
        kw[k] = ast.literal_eval(v)
    coarse = NetworkEstimator.from_checkpoint("pretrained-coarse", precision="auto", **kw)
    coarse.estimate(seq, prev[:4], cur[:4])
    fine.refine_pairs(seq.ranges[:4], seq.angles[:4], seq.ranges[1:5], seq.angles[1:5], np.zeros((4, 3)), 1)
    t0 = time.perf_counter()
    est = coarse.estimate(seq, prev, cur)
    t1 = time.perf_counter()
    out = [(0, est.poses)]
    for p in [int(x) for x in rp.split(",")] if rp else []:
        t2 = time.perf_counter()
        poses, _ = fine.refine_pairs(seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur], est.poses, p)
        out.append((p, poses, time.perf_counter() - t2))
    print(
        f"{data} coarse {opts or 'keyframe-search'}: {(t1 - t0) / n * 1e3:.2f} ms, failed {failed(est.poses)}; "
        + "; ".join(f"+{o[0]} universal passes: failed {failed(o[1])}, +{o[2] / n * 1e3:.2f} ms" for o in out[1:]),
        flush=True,
    )
