"""The wide matcher's fine stage, branch and bound against exhaustive, at the coarse stage's poses: time, and whether
the poses and covariances agree. python results/cost/fine_ex.py DATA PAIRS"""
import dataclasses
import sys
import time

import numpy as np

from baselines.csm.matcher import match
from baselines.methods import csm_coarse_to_fine
from gridodom.cli import load_sequences

seq = load_sequences([sys.argv[1]], "test")[0]
n = int(sys.argv[2])
est = csm_coarse_to_fine(preset="wide")
cc = est.coarse.config
fc, fe = (dataclasses.replace(est.fine.config, method=m) for m in ("bnb", "exhaustive"))
firsts = [match(seq.scan(i), seq.scan(i + 1), None, cc, covariance=False) for i in range(n)]
match(seq.scan(0), seq.scan(1), firsts[0].pose, fe)
for _ in range(2):
    tb = te = 0.0
    same = 0
    dcov = dmax = 0.0
    for i in range(n):
        t0 = time.perf_counter()
        b = match(seq.scan(i), seq.scan(i + 1), firsts[i].pose, fc)
        t1 = time.perf_counter()
        e = match(seq.scan(i), seq.scan(i + 1), firsts[i].pose, fe)
        t2 = time.perf_counter()
        tb += t1 - t0
        te += t2 - t1
        same += bool(np.abs(b.pose - e.pose).max() < 1e-6)
        dmax = max(dmax, float(np.abs(b.pose - e.pose).max()))
        dcov = max(dcov, float(np.abs(b.covariance - e.covariance).max() / np.abs(b.covariance).max()))
    print(f"fine bnb {1e3*tb/n:.2f} exhaustive {1e3*te/n:.2f} ms/pair; same pose (1e-6) {same}/{n}, max diff {dmax:.2e}; max rel cov diff {dcov:.2e}")
