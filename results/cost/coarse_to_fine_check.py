"""CoarseToFineCSM, which searches the coarse match's covariance only where the pair keeps it, against the earlier
form (every coarse match with its covariance, then the fine one): the same poses, covariances and ok, and the time of
each, twice interleaved. python results/cost/coarse_to_fine_check.py data/carmen/intel data/carmen/aces"""

import sys
import time

import numpy as np

from baselines.csm.config import CSMConfig
from baselines.csm.matcher import match
from baselines.csm.odometry import CoarseToFineCSM
from gridodom.cli import load_sequences
from gridodom.config import load_config
from gridodom.evaluation import Estimates
from gridodom.presets import matcher_preset


def earlier(est: CoarseToFineCSM, seq, prev, cur) -> Estimates:
    first = est.coarse.estimate(seq, prev, cur)
    poses, cov, ok = first.poses.copy(), first.cov.copy(), first.ok.copy()
    for n, (i, j) in enumerate(zip(prev, cur)):
        if ok[n]:
            m = match(seq.scan(int(i)), seq.scan(int(j)), first.poses[n], est.fine.config, est.fine.prior(seq, i, j))
            if m.ok:
                poses[n], cov[n] = m.pose, m.covariance
    return Estimates(poses, cov, ok)


def main(paths: list[str]) -> None:
    coarse = load_config(CSMConfig, "configs/csm.yaml", matcher_preset("wide-coarse")).matcher
    fine = load_config(CSMConfig, "configs/csm.yaml", matcher_preset("wide-fine")).matcher
    for data in paths:
        seq = load_sequences([data], "test")[0]
        n = len(seq) - 1
        prev, cur = np.arange(n), np.arange(1, n + 1)
        est = CoarseToFineCSM(coarse, fine)
        est.estimate(seq, prev[:3], cur[:3])  # warm
        runs = {"now": est.estimate, "earlier": lambda *a, est=est: earlier(est, *a)}
        ms, out = {k: [] for k in runs}, {}
        for _ in range(2):
            for k, run in runs.items():
                t0 = time.perf_counter()
                out[k] = run(seq, prev, cur)
                ms[k].append(round((time.perf_counter() - t0) / n * 1e3, 2))
        a, b = out["now"], out["earlier"]
        same = all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("poses", "cov", "ok"))
        print(f"{data}: {n} pairs; poses, covariances and ok identical: {same}; ms/pair {ms}")


if __name__ == "__main__":
    main(sys.argv[1:])
