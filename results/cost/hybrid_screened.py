"""The keyframe hybrid (`keyframe-wide`) with its network searching as `keyframe-search` now does (the coarse network
screens every start, the universal one finishes the best 3) against its own 40-pass search; counts and times of one
run each. python results/cost/hybrid_screened.py DATA..."""

import os
import sys

from baselines.methods import hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.presets import KEYFRAME_SEARCH
from gridodom.report import machine_info
from gridodom.speed import count_passes

m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
SCREEN = {k: KEYFRAME_SEARCH[k] for k in ("passes", "check_passes", "screen_keep", "proposer", "proposer_passes",
                                          "proposer_checks")}
for data in sys.argv[1:]:
    seqs = load_sequences([data], "test")
    for row, kw in (("own search", {}), ("screened", SCREEN)):
        est = hybrid("pretrained", preset="keyframe-wide", **kw)
        seen = count_passes(est.network)
        s = evaluate(est, seqs, progress=False, threads=2).summary
        print(f"{data} {row}: failed {round(s['fail_rate'] * s['steps'])} ({100 * s['fail_rate']:.2f} %), seg10 "
              f"{s['seg10_trans_pct']:.2f} %, {s['ms_per_pair']:.2f} ms/pair, passes {seen['rows'] / s['steps']:.1f} + "
              f"{seen['proposer_rows'] / s['steps']:.1f}; load {os.getloadavg()[0]:.2f}", flush=True)
