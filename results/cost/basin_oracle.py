"""Are the coarse network's keyframe failures missed basins or wrong picks? For each pair: the search's answers
after the screen's passes (every start) and after the full search (the kept ones), and whether any of them is
within the failed-step rule. python results/cost/basin_oracle.py CKPT DATA [key=value ...]"""

import ast
import sys

import numpy as np

from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.cli import load_sequences
from gridodom.metrics import failed_steps
from gridodom.odometer import NetworkEstimator
from gridodom.presets import network_preset
from gridodom.threads import set_cpu_threads

set_cpu_threads(2)
ckpt, data = sys.argv[1:3]
kw = network_preset("keyframe-search")
for o in sys.argv[3:]:
    k, _, v = o.partition("=")
    kw[k] = ast.literal_eval(v)
seq = load_sequences([data], "test")[0]
n = len(seq) - 1
prev, cur = np.arange(n), np.arange(1, n + 1)
truth = se2.relative_steps(seq.poses)
est = NetworkEstimator.from_checkpoint(ckpt, precision="auto", **kw)
r0, a0, r1, a1 = seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur]
from gridodom.odometer import _pair_arrays  # noqa: E402

r0, a0, r1, a1 = _pair_arrays(r0, a0, r1, a1, "oracle")
inits = est._starts(r0, a0, r1, a1)
sp = est.screen_passes
early = [est._refined(r0, a0, r1, a1, init, sp) for init in inits]
ep = np.stack([e[0] for e in early])
ec = np.stack([e[1] for e in early])
ok_e = np.stack([~failed_steps(se2.relative(truth, p)) for p in ep])  # (K, M)
full = [est._candidate(r0, a0, r1, a1, p, est.passes - sp) for p in ep]
fp = np.stack([f[0] for f in full])
fs = np.stack([f[2] for f in full])
ok_f = np.stack([~failed_steps(se2.relative(truth, p)) for p in fp])
win = np.argmin(fs, axis=0)
cols = np.arange(n)
ok_pick = ok_f[win, cols]
final = est.estimate(seq, prev, cur)
ok_final = ~failed_steps(se2.relative(truth, final.poses))
agree = scan_agreement(r0, a0, r1, a1, fp)
print(f"{data}: {len(inits)} starts, {n} pairs; final answer failed {int((~ok_final).sum())}")
print(f"  no start in the basin after {sp} passes: {int((~ok_e.any(0)).sum())}; "
      f"after {est.passes} passes + check: {int((~ok_f.any(0)).sum())}")
print(f"  every start searched to the end, the lowest score: failed {int((~ok_pick).sum())}; "
      f"of those a right one existed: {int((~ok_pick & ok_f.any(0)).sum())}")
for i in np.flatnonzero(~ok_final):
    good = np.flatnonzero(ok_f[:, i])
    t = truth[i]
    print(f"  pair {i}: truth ({t[0]:.2f}, {t[1]:.2f}, {np.degrees(t[2]):.0f} deg); picked start {win[i]}, "
          f"right starts {good.tolist()}; score picked {fs[win[i], i]:.1f} agree {agree[win[i], i]:.2f}; "
          + (f"best right score {fs[good, i].min():.1f} agree {agree[good, i].max():.2f}" if len(good) else ""))
