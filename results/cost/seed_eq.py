"""The wide matcher with and without seeds (near the answer, random): ms a pair and whether the estimates are the
same. python results/cost/seed_eq.py DATA PAIRS"""
import sys
import time

import numpy as np

from baselines.methods import csm_coarse_to_fine
from gridodom.cli import load_sequences

seq = load_sequences([sys.argv[1]], "test")[0]
n = int(sys.argv[2])
est = csm_coarse_to_fine(preset="wide")
prev, cur = np.arange(n), np.arange(1, n + 1)
est.estimate(seq, prev[:3], cur[:3], seeds=np.zeros((3, 3)))
rng = np.random.default_rng(0)
for _ in range(2):
    t0 = time.perf_counter()
    a = est.estimate(seq, prev, cur)
    t1 = time.perf_counter()
    good = a.poses + rng.normal(0, [0.03, 0.03, 0.01], a.poses.shape)  # a guess near the answer
    t2 = time.perf_counter()
    b = est.estimate(seq, prev, cur, seeds=good)
    t3 = time.perf_counter()
    bad = rng.uniform(-1, 1, a.poses.shape) * [2, 2, 0.7]
    t4 = time.perf_counter()
    c = est.estimate(seq, prev, cur, seeds=bad)
    t5 = time.perf_counter()
    print(f"plain {1e3*(t1-t0)/n:.2f} near-seed {1e3*(t3-t2)/n:.2f} random-seed {1e3*(t5-t4)/n:.2f} ms/pair; "
          f"same near {np.array_equal(a.poses, b.poses)} random {np.array_equal(a.poses, c.poses)} cov {np.array_equal(a.cov, b.cov)}")
