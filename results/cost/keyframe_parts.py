"""Where the keyframe hybrid's time goes (`hybrid-universal-wide`, preset keyframe-wide, without the pipeline so that
the parts add up): the network's calls, the small windows, the wide matcher's calls and the scans' agreement, in ms a
pair, against the wide matcher alone; two rounds (the first one warms up). Then the parts of one small window.

python results/cost/keyframe_parts.py DATA
"""
import os
import sys
import time

import numpy as np
import torch

import baselines.csm.matcher as matcher
import baselines.hybrid as hyb
from baselines.methods import csm_coarse_to_fine, hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.report import machine_info

torch.set_num_threads(2)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
seqs = load_sequences([sys.argv[1]], "test")
spent: dict[str, float] = {}
calls: dict[str, int] = {}


def timed(fn, key):
    def run(*a, **k):
        t = time.perf_counter()
        out = fn(*a, **k)
        spent[key] = spent.get(key, 0.0) + time.perf_counter() - t
        calls[key] = calls.get(key, 0) + 1
        return out
    return run


match_points, agreement = hyb.match_points, hyb.scan_agreement
for rep in range(2):
    spent.clear()
    calls.clear()
    est = hybrid("pretrained", name="keyframe-wide", preset="keyframe-wide", pipeline=False)
    est.network.estimate = timed(est.network.estimate, "network")
    est._ask_fallback = timed(est._ask_fallback, "wide matcher")
    hyb.match_points = timed(match_points, "small windows")  # the hybrid's own calls only (the wide one has its own)
    hyb.scan_agreement = timed(agreement, "agreement")
    t0 = time.perf_counter()
    s = evaluate(est, seqs, progress=False).summary
    total = time.perf_counter() - t0
    hyb.match_points, hyb.scan_agreement = match_points, agreement
    n = s["steps"]
    wide = csm_coarse_to_fine(preset="wide", name="csm-bnb-wide")
    t0 = time.perf_counter()
    evaluate(wide, seqs, progress=False)
    alone = time.perf_counter() - t0
    print(f"round {rep}: hybrid {1e3 * total / n:.2f} ms a pair (" + ", ".join(
        f"{k} {1e3 * v / n:.2f} in {calls[k]} calls" for k, v in spent.items())
        + f"); the wide matcher alone {1e3 * alone / n:.2f}; load {os.getloadavg()[0]:.2f}", flush=True)

# one small window at the keyframe cap (0.15 m, +-1.5 deg, every 2nd heading), warm, by part
parts: dict[str, float] = {}
for name in ("build_likelihood_field", "exhaustive_scores", "volume_covariance", "refine_pose"):
    mod = matcher.cv if name == "volume_covariance" else matcher
    fn = getattr(mod, name)

    def part(*a, _fn=fn, _name=name, **k):
        t = time.perf_counter()
        out = _fn(*a, **k)
        parts[_name] = parts.get(_name, 0.0) + time.perf_counter() - t
        return out
    setattr(mod, name, part)
est = hybrid("pretrained", name="keyframe-wide", preset="keyframe-wide", pipeline=False)
seq = seqs[0]
points = hyb._PreparedScans(seq, est.matcher)
k = min(200, len(seq) - 1)
for rep in range(2):
    parts.clear()
    t0 = time.perf_counter()
    for i in range(k):
        qry = points.query(i + 1)
        size = (0.15, 1.5, float(np.degrees(2 * matcher.lattice_step(qry, est.matcher))))
        matcher.match_points(points.reference(i), qry, np.array([0.5, 0.0, 0.1]), est._small, size)
    if rep:
        print(f"a small window: {1e3 * (time.perf_counter() - t0) / k:.3f} ms (" + ", ".join(
            f"{p} {1e3 * v / k:.3f}" for p, v in parts.items()) + ")", flush=True)
