"""The keyframe hybrids of the two shipped networks, interleaved in one process: `keyframe-coarse` (the coarse network
alone) against `keyframe-wide` (the coarse network's screen, then one pass of the universal network) and a variant
with two coarse passes before the screen, the 40-pass search keyframe-wide ran before and the wide matcher; failed
steps, seg10, ms and passes a pair.

python results/cost/keyframe_wide.py DATA REPS [VARIANT ...]            (whole test split, every pair)
python results/cost/keyframe_wide.py DATA REPS [VARIANT ...] --skip K   (every K-th scan: a 10 Hz log as a keyframe log)
"""

import argparse
import os

import torch

from baselines.methods import csm_coarse_to_fine, hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate, run_sequence
from gridodom.metrics import failed_steps
from gridodom.presets import _KEYFRAME_HYBRID, KEYFRAME_SEARCH
from gridodom.report import machine_info
from gridodom.speed import count_passes

# the search keyframe-wide ran until 2026-12-25: the network's own 2 passes from 10 starts, the best 3 two more
OLD_WIDE = {**_KEYFRAME_HYBRID, **{k: KEYFRAME_SEARCH[k] for k in ("agree_weight", "motion_start", "motion_weight",
                                                                  "screen_keep", "keyframe_m", "starts")},
            "passes": 4, "check_passes": 2, "screen_passes": 2}
VARIANTS = {
    "keyframe-coarse": ("pretrained-coarse", {"preset": "keyframe-coarse"}),
    "keyframe-wide": ("pretrained", {"preset": "keyframe-wide"}),
    "wide-2-coarse": ("pretrained", {"preset": "keyframe-wide", "proposer_passes": 2}),
    "wide-3-headings": ("pretrained", {"preset": "keyframe-wide", "heading_proposals": 3}),
    "wide-4-starts": ("pretrained", {"preset": "keyframe-wide", "starts": [(0.0, 0.0, 0.0), (0.7, 0.0, 0.0),
                                                                         (0.7, 0.0, -0.61), (0.7, 0.0, 0.61)]}),
    "wide-6-starts": ("pretrained", {"preset": "keyframe-wide", "starts": [(0.0, 0.0, 0.0), (0.7, 0.0, 0.0),
                                                                         (0.7, 0.0, -0.61), (0.7, 0.0, 0.61),
                                                                         (1.05, 0.0, 0.0), (1.4, 0.0, 0.0)]}),
    "wide-keep-3": ("pretrained", {"preset": "keyframe-wide", "screen_keep": 3}),
    "wide-motion": ("pretrained", {"preset": "keyframe-wide", "motion_start": True, "motion_weight": 5.0}),
    "old-40-pass": ("pretrained", OLD_WIDE),
    # the small window searching every heading of the full lattice, not every 2nd (the 10 Hz hybrid's since 12-25)
    "wide-every-heading": ("pretrained", {"preset": "keyframe-wide", "angular_step_factor": 1}),
    "coarse-every-heading": ("pretrained-coarse", {"preset": "keyframe-coarse", "angular_step_factor": 1}),
    # the small window on the wide fine stage's field (0.05 m cells, sigma 0.1 m) instead of the 10 Hz one (0.02, 0.015)
    "wide-fine-window": ("pretrained", {"preset": "keyframe-wide", "overrides": ["matcher.resolution_m=0.05",
                                                                                 "matcher.sigma_m=0.1",
                                                                                 "matcher.covariance_beta=0.3"]}),
    "csm-wide": (None, {}),
}

p = argparse.ArgumentParser()
p.add_argument("data")
p.add_argument("reps", nargs="?", type=int, default=1)
p.add_argument("variants", nargs="*", default=list(VARIANTS))
p.add_argument("--skip", type=int, default=1)
a = p.parse_args()
torch.set_num_threads(2)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
seqs = load_sequences([a.data], "test")
for _ in range(a.reps):
    for name in a.variants:
        ckpt, kw = VARIANTS[name]
        est = hybrid(ckpt, name=name, **kw) if ckpt else csm_coarse_to_fine(preset="wide", name=name)
        seen = count_passes(est.network) if ckpt else {"rows": 0, "proposer_rows": 0}
        if a.skip == 1:
            s = evaluate(est, seqs, progress=False).summary
            fails, steps, ms, seg = round(s["fail_rate"] * s["steps"]), s["steps"], s["ms_per_pair"], s["seg10_trans_pct"]
        else:  # every skip-th scan; the failures of the chained steps against the reference
            fails = steps = 0
            secs = 0.0
            for q in seqs:
                r = run_sequence(est, q, skip=a.skip, progress=False)
                err = se2.relative(se2.relative(r.ref_poses[:-1], r.ref_poses[1:]), r.est_rel)
                f = failed_steps(err, r.flagged)
                fails, steps, secs = fails + int(f.sum()), steps + len(f), secs + r.seconds
            ms, seg = 1e3 * secs / steps, float("nan")
        print(f"{a.data} every {a.skip}: {name}: failed {fails} of {steps} ({100 * fails / steps:.2f} %), seg10 {seg:.2f} %, "
              f"{ms:.2f} ms/pair, passes {seen['rows'] / steps:.2f} ({ckpt}) + {seen['proposer_rows'] / steps:.2f} (its proposer); "
              f"load {os.getloadavg()[0]:.2f}" + (f" | {est.counts_note()}" if ckpt else ""), flush=True)
