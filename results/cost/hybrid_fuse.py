"""10 Hz hybrid: the small window's answer fused with the network's proposal by their covariances (a prototype,
by patching; drift only). Along a corridor the window's correlation is flat and the network knows more.
python results/cost/hybrid_fuse.py DATA SPLIT ROW...   ROW: K|M[|fuse]: K coarse proposer passes, M of the
universal network; "fuse" fuses (information-weighted, about the window's answer)."""

import sys

import numpy as np

from baselines.methods import hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import Estimates, evaluate

data, split = sys.argv[1:3]
seqs = load_sequences([data], split)


def fused(net: Estimates, out: Estimates) -> Estimates:
    poses, cov = out.poses.copy(), out.cov.copy()
    for n in range(len(poses)):
        cn, cc = net.cov[n], out.cov[n]
        if not (net.ok[n] and out.ok[n] and np.all(np.isfinite(cn)) and np.all(np.isfinite(cc))):
            continue
        try:
            a, b = np.linalg.inv(cn), np.linalg.inv(cc)
        except np.linalg.LinAlgError:
            continue
        d = net.poses[n] - out.poses[n]
        d[2] = se2.wrap_angle(d[2])
        c = np.linalg.inv(a + b)
        poses[n] = out.poses[n] + c @ (a @ d)
        poses[n, 2] = se2.wrap_angle(poses[n, 2])
        cov[n] = c
    return Estimates(poses, cov, out.ok)


for row in sys.argv[3:]:
    k, m, *flag = row.split("|")
    kw = {"passes": int(m)}
    if int(k):
        kw.update(proposer_passes=int(k))
    est = hybrid("pretrained", **kw)
    if flag and flag[0] == "fuse":
        plain = est._refine
        est._refine = lambda net, prev, cur, points, plain=plain: fused(net, plain(net, prev, cur, points))
    ev = evaluate(est, seqs, progress=False, threads=1)
    per = ", ".join(f"{r['sequence'].split('-')[-1] if 'sequence' in r else ''} {r['seg10_trans_pct']:.2f}"
                    for r in ev.rows)
    s = ev.summary
    print(f"{data} {split} hybrid {row}: seg10 {s['seg10_trans_pct']:.2f} % / {s['seg10_rot_deg_per_m']:.3f} deg/m "
          f"(per sequence: {per}); passes {est.network.passes} + proposer {est.network.proposer_passes}", flush=True)
