"""The keyframe hybrid's arbitrations: the scans' agreement under the small window's answer and under the wide matcher's,
and whether each answer fails (reference poses read only to score)."""

import sys

sys.path.insert(0, "results/cost")
import numpy as np
from lite_study import build

from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.cli import load_sequences
from gridodom.metrics import failed_steps
from gridodom.threads import set_cpu_threads

set_cpu_threads(2)
ckpt, data, row = sys.argv[1:4]
seq = load_sequences([data], "test")[0]
truth = se2.relative_steps(seq.poses)
est, net = build(ckpt, row)
rec = []
orig = est._arbitrate


def spy(s, i, j, n, poses, cov, ok):
    mine = poses[n].copy()
    took = orig(s, i, j, n, poses, cov, ok)
    wide = est.fallback.estimate(s, [i], [j]).poses[0]
    ag = scan_agreement(s.ranges[[i]], s.angles[[i]], s.ranges[[j]], s.angles[[j]], np.stack([mine, wide])[:, None])[
        :, 0
    ]
    rec.append((i, ag[0], ag[1], took, mine, wide))
    return took


est._arbitrate = spy
n = len(seq) - 1
est.estimate(seq, np.arange(n), np.arange(1, n + 1))


def fails(p, i):
    e = se2.relative(truth[i], p)
    return bool(failed_steps(e)[0])


print(f"{len(rec)} arbitrations")
rows = [(a0, a1, took, fails(m, i), fails(w, i)) for i, a0, a1, took, m, w in rec]
for thr in (0.8, 0.85, 0.9, 0.93, 0.95, 0.97, 1.01):
    skip = [r for r in rows if r[0] >= thr]
    lost = sum(1 for r in skip if r[2] and r[3] and not r[4])  # a fix the arbitration made that skipping loses
    gained = sum(1 for r in skip if r[2] and not r[3] and r[4])  # a break it made
    print(
        f"skip where small-window agreement >= {thr}: {len(skip)} skipped; fixes lost {lost}, breaks avoided {gained}"
    )
fixed = [r for r in rows if r[2] and r[3] and not r[4]]
print(
    "agreement of the small window's answer where the arbitration fixed a failure:",
    sorted(round(r[0], 3) for r in fixed),
)
