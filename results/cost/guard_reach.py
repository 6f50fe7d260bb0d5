"""For the pairs the keyframe hybrid sends to the wide matcher: how far the truth lies from the network's proposal.
python results/cost/guard_reach.py CKPT DATA ROW"""

import sys

import numpy as np

sys.path.insert(0, "results/cost")
from lite_study import build

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.metrics import failed_steps

ckpt, data, row = sys.argv[1:4]
seq = load_sequences([data], "test")[0]
est, net = build(ckpt, row)
asked = []
orig = est.fallback.estimate


def spy(s, p, c):
    asked.append(int(c[0]) - 1)
    return orig(s, p, c)


est.fallback.estimate = spy
ev = evaluate(est, [seq], progress=False, threads=2)
r = ev.results[0]
truth = se2.relative_steps(r.ref_poses)
n = len(truth)
prop = net.estimate(seq, np.arange(n), np.arange(1, n + 1)).poses


def err(p):
    e = se2.relative(truth, p)
    return np.hypot(e[:, 0], e[:, 1]), np.degrees(np.abs(e[:, 2]))


def failed(p):
    return failed_steps(se2.relative(truth, p))


fh = failed(r.est_rel)
fp = failed(prop)
asked = np.unique(asked)
t, a = err(prop)
print(
    f"{row}: hybrid failed {fh.sum()}, proposal failed {fp.sum()}, {len(asked)} pairs asked the wide matcher; {est.counts_note()}"
)
A = np.zeros(n, bool)
A[asked] = True
for name, m in (
    ("asked, proposal failed", A & fp),
    ("asked, proposal fine", A & ~fp),
    ("not asked, proposal failed", ~A & fp),
):
    print(f"  {name}: {m.sum()}; hybrid fails {np.sum(m & fh)}")
sel = A & fp
for lin, ang in ((0.3, 10), (0.5, 15), (0.75, 20), (1.0, 30), (2.0, 45)):
    inside = (
        sel
        & (np.abs(se2.relative(prop, truth)[:, 0]) <= lin)
        & (np.abs(se2.relative(prop, truth)[:, 1]) <= lin)
        & (a <= ang)
    )
    print(
        f"  proposal failed and asked: truth within +-{lin} m / +-{ang} deg of the proposal: {inside.sum()} of {sel.sum()}"
    )
