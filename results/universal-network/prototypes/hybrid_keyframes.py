"""Prototype, not in the package: the 10 Hz hybrid matched against keyframes (results/universal-network).

    python results/universal-network/prototypes/hybrid_keyframes.py DATA SPLIT TAG REACH_M REACH_DEG

The hybrid's own steps plan the keyframes (``plan_keyframes``); the hybrid then matches (keyframe, scan)
pairs as it matches consecutive ones (its network from zero motion, its small window, its escalations
centred on zero motion: why it fails beyond ~0.5 m). REACH_M 0: the plain hybrid. Writes runs/prototypes/TAG.
"""
import sys

import numpy as np

from baselines.hybrid import hybrid_from_checkpoint
from gridodom.cli import load_sequences
from gridodom.evaluation import Estimates
from gridodom.odometer import keyframe_steps, plan_keyframes
from gridodom.report import evaluate_and_write


class HKF:
    """hybrid steps, then the hybrid on (keyframe, scan) pairs; keyframes planned from the hybrid's own steps"""
    def __init__(self, reach_m, reach_deg):
        self.h = hybrid_from_checkpoint("pretrained", name="h")
        self.reach, self.rad = reach_m, np.radians(reach_deg)
        self.name = "hkf"
        self.state = (None, None)

    def estimate(self, seq, prev, cur):
        prev, cur = np.asarray(prev), np.asarray(cur)
        base = self.h.estimate(seq, prev, cur)
        name, st = self.state
        st = st if name == seq.name else None
        kf, guess, last = plan_keyframes(np.concatenate([prev[:1], cur]), base.poses, base.ok, self.reach, self.rad, st)
        rows = np.flatnonzero((kf >= 0) & (kf != prev))
        ref = np.full((len(cur), 3), np.nan)
        ref[kf == prev] = base.poses[kf == prev]
        if len(rows):
            ref[rows] = self.h.estimate(seq, kf[rows], cur[rows]).poses
        poses = base.poses.copy()
        done = kf >= 0
        poses[done] = keyframe_steps(prev, kf, ref, st)[done]
        last.pose = np.zeros(3) if last.keyframe == cur[-1] else ref[-1]
        self.state = (seq.name, last)
        return Estimates(poses, base.cov, base.ok & np.all(np.isfinite(poses), 1))

data, split, tag, reach, deg = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
est = HKF(reach, deg) if reach > 0 else hybrid_from_checkpoint("pretrained", name="h")
seqs = load_sequences([data], split)
ev = evaluate_and_write(est, seqs, f"runs/prototypes/{tag}", {}, plots=False, progress=False, log=lambda *a: None)
s = ev.summary
print(f"{tag}: fail {100*s['fail_rate']:.1f} % seg10 {s['seg10_trans_pct']:.2f} % {s['seg10_rot_deg_per_m']:.3f} RMS {s['rms_trans_m']:.4f} {s['rms_rot_deg']:.3f} {s['ms_per_pair']:.1f} ms/pair", flush=True)
