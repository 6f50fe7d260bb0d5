"""The keyframe hybrid (`keyframe-wide`) with its network searching as `keyframe-search` now does (the coarse network
screens every start, the universal one finishes the best 3) against its own 40-pass search; counts and times of one
run each. python results/cost/hybrid_screened.py DATA...

Written when `keyframe-wide` was the 40-pass search: that preset has changed since (results/cost/README.md,
"2026-12-25 (morning)"), so the old one is spelled out here."""

import os
import sys

from baselines.methods import hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.presets import _KEYFRAME_HYBRID, KEYFRAME_SEARCH, KEYFRAME_STARTS_DEG
from gridodom.report import machine_info
from gridodom.speed import count_passes

m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
SCREEN = {k: KEYFRAME_SEARCH[k] for k in ("passes", "check_passes", "screen_keep", "proposer", "proposer_passes",
                                          "proposer_checks")}
OWN_SEARCH = {**_KEYFRAME_HYBRID, "passes": 4, "check_passes": 2, "agree_weight": KEYFRAME_SEARCH["agree_weight"],
              "motion_start": True, "motion_weight": 5.0, "screen_keep": 3, "screen_passes": 2, "keyframe_m": 0.0,
              "starts": KEYFRAME_SEARCH["starts"]}
assert len(KEYFRAME_STARTS_DEG) == len(OWN_SEARCH["starts"])
for data in sys.argv[1:]:
    seqs = load_sequences([data], "test")
    for row, kw in (("own search", {}), ("screened", SCREEN)):
        est = hybrid("pretrained", **{**OWN_SEARCH, **kw})
        seen = count_passes(est.network)
        s = evaluate(est, seqs, progress=False, threads=2).summary
        print(f"{data} {row}: failed {round(s['fail_rate'] * s['steps'])} ({100 * s['fail_rate']:.2f} %), seg10 "
              f"{s['seg10_trans_pct']:.2f} %, {s['ms_per_pair']:.2f} ms/pair, passes {seen['rows'] / s['steps']:.1f} + "
              f"{seen['proposer_rows'] / s['steps']:.1f}; load {os.getloadavg()[0]:.2f}", flush=True)
