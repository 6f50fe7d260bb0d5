"""Prototype, not in the package: the direct steps and the keyframe matches fused (results/universal-network).

    python results/universal-network/prototypes/fused_keyframes.py DATA SPLIT TAG STEP_SCALE

The shipped network's keyframe matches (``keyframe_m`` 1 m / 30 deg) and its direct steps, per keyframe:
the poses of its scans that best explain both (least squares, each residual weighted by the inverse of
its covariance; the direct steps' covariances times STEP_SCALE, as their errors repeat). Slow (scipy per
keyframe, 25-70 ms per pair): a linear solve of the block-tridiagonal system would do. Writes
runs/prototypes/TAG.
"""
import sys

import numpy as np
from scipy.optimize import least_squares

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import Estimates
from gridodom.odometer import NetworkEstimator, keyframe_steps, plan_keyframes
from gridodom.report import evaluate_and_write


def _wh(c):
    w = np.linalg.cholesky(np.linalg.inv(c + 1e-12 * np.eye(3)))
    return w.T  # r^T C^-1 r = |W r|^2

class Fused:
    def __init__(self, step_scale):
        self.net = NetworkEstimator.from_pretrained()
        self.scale = step_scale  # inflate the direct steps' covariance (their errors repeat)
        self.name = "fused"
        self.state = (None, None)

    def estimate(self, seq, prev, cur):
        prev, cur = np.asarray(prev), np.asarray(cur)
        net = self.net
        base = net._estimate_steps(seq, prev, cur)
        name, st = self.state
        st = st if name == seq.name else None
        kf, guess, last = plan_keyframes(np.concatenate([prev[:1], cur]), base.poses, base.ok, net.keyframe_m,
                                         np.radians(net.keyframe_deg), st)
        rows = np.flatnonzero(kf >= 0)
        ref, rc = np.full((len(cur), 3), np.nan), np.full((len(cur), 3, 3), np.nan)
        k, j = kf[rows], cur[rows]
        ref[rows], rc[rows] = net.refine_pairs(seq.ranges[k], seq.angles[k], seq.ranges[j], seq.angles[j],
                                               guess[rows], net.keyframe_passes)
        # groups of consecutive rows sharing a keyframe
        fused = ref.copy()
        n = 0
        while n < len(cur):
            if kf[n] < 0:
                n += 1
                continue
            m = n
            while m + 1 < len(cur) and kf[m + 1] == kf[n]:
                m += 1
            idx = np.arange(n, m + 1)
            anchor = np.zeros(3) if kf[n] == prev[n] else st.pose
            W_s = [_wh(self.scale * base.cov[i]) for i in idx]
            W_k = [_wh(rc[i]) for i in idx]
            def res(x, idx=idx, anchor=anchor, W_s=W_s, W_k=W_k):
                X = x.reshape(-1, 3)
                out = []
                for t, i in enumerate(idx):
                    a = anchor if t == 0 else X[t - 1]
                    d = se2.relative(base.poses[i], se2.relative(a, X[t]))
                    d[2] = se2.wrap_angle(d[2])
                    out.append(W_s[t] @ d)
                    e = se2.relative(ref[i], X[t])
                    e[2] = se2.wrap_angle(e[2])
                    out.append(W_k[t] @ e)
                return np.concatenate(out)
            sol = least_squares(res, ref[idx].ravel(), method="lm", max_nfev=50)
            fused[idx] = sol.x.reshape(-1, 3)
            n = m + 1
        poses = base.poses.copy()
        done = kf >= 0
        poses[done] = keyframe_steps(prev, kf, fused, st)[done]
        last.pose = np.zeros(3) if last.keyframe == cur[-1] else fused[-1]
        self.state = (seq.name, last)
        return Estimates(poses, base.cov, base.ok)

data, split, tag, scale = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
seqs = load_sequences([data], split)
ev = evaluate_and_write(Fused(scale), seqs, f"runs/prototypes/{tag}", {}, plots=False, progress=False, log=lambda *a: None)
s = ev.summary
print(f"{tag}: fail {100*s['fail_rate']:.1f} % seg10 {s['seg10_trans_pct']:.2f} % {s['seg10_rot_deg_per_m']:.3f} RMS {s['rms_trans_m']:.4f} {s['rms_rot_deg']:.3f} {s['ms_per_pair']:.1f} ms/pair", flush=True)
