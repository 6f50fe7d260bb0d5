"""scan_agreement (a numba kernel over cells of the tolerance) against the rule written plainly with a KD-tree per
scan (the kernel's test reference, as the search ran until 2026-12-22): ms per pair and candidate, aces pairs.
python results/cost/prototypes/agreement_cost.py
"""
import time

import numpy as np

from data_tools.readers import read_input
from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.report import machine_info
from tests.test_agreement import SAMPLE, _reference_agreement

seq = read_input(SAMPLE)[0]
idx = np.arange(0, 200)
r0, a0, r1, a1 = seq.ranges[idx], seq.angles[idx], seq.ranges[idx + 1], seq.angles[idx + 1]
truth = se2.relative(seq.poses[idx], seq.poses[idx + 1])
poses = np.stack([truth + np.random.default_rng(k).normal(0, 0.1, truth.shape) for k in range(4)])
m = machine_info()
print(f"{m['cpu']} ({', '.join(m['cpu_flags'])}); {len(idx)} pairs x {len(poses)} candidates")
scan_agreement(r0[:2], a0[:2], r1[:2], a1[:2], poses[:, :2])  # compiled (or loaded from the cache) first
for name, fn in (("kernel", scan_agreement), ("kd-tree", _reference_agreement)) * 2:
    t = time.perf_counter()
    fn(r0, a0, r1, a1, poses)
    print(f"  {name}: {1e3 * (time.perf_counter() - t) / poses.shape[0] / len(idx):.3f} ms per pair and candidate")
