"""Stand-ins for the public keyframe logs this project does not have: 10 Hz sequences it never trained or chose a
setting on, taken every K-th scan (a keyframe log), each keyframe method as it ships now against what it replaced.

Rows: the network alone (`keyframe-search` now; `old-search`: the universal network's own 40-pass search it ran
until 2026-12-25), the keyframe hybrid (`keyframe-wide` now; `old-wide`: its 40-pass search) and the wide matcher.
Failed steps of the chained keyframe steps against the reference, passes a pair.

python results/cost/hidden_proxies.py DATA SPLIT SKIP [ROW ...]
"""

import os
import sys

import torch

from baselines.methods import csm_coarse_to_fine, hybrid, network
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import run_sequence
from gridodom.metrics import failed_steps
from gridodom.presets import _KEYFRAME_HYBRID, KEYFRAME_SEARCH
from gridodom.report import machine_info
from gridodom.speed import count_passes

OLD_SEARCH = {k: KEYFRAME_SEARCH[k] for k in ("agree_weight", "motion_start", "motion_weight", "screen_keep",
                                              "keyframe_m", "starts")} | {"passes": 4, "check_passes": 2,
                                                                          "screen_passes": 2, "proposer_passes": 0,
                                                                          "proposer_keyframe_passes": 0}
ROWS = {
    "keyframe-search": lambda: network("pretrained", preset="keyframe-search"),
    "old-search": lambda: network("pretrained", **OLD_SEARCH),
    "search-2-passes": lambda: network("pretrained", preset="keyframe-search", passes=2),
    "search-own-check": lambda: network("pretrained", preset="keyframe-search", proposer_checks=False),
    "search-keep-4": lambda: network("pretrained", preset="keyframe-search", screen_keep=4),
    "search-3-coarse": lambda: network("pretrained", preset="keyframe-search", proposer_passes=3),
    "search-3-coarse-own-check": lambda: network("pretrained", preset="keyframe-search", proposer_passes=3,
                                                 proposer_checks=False),
    "keyframe-wide": lambda: hybrid("pretrained", preset="keyframe-wide"),
    "old-wide": lambda: hybrid("pretrained", **_KEYFRAME_HYBRID, **OLD_SEARCH),
    "csm-wide": lambda: csm_coarse_to_fine(preset="wide", name="csm-wide"),
}

data, split, skip = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = sys.argv[4:] or list(ROWS)
torch.set_num_threads(2)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
seqs = load_sequences([data], split)
for name in rows:
    est = ROWS[name]()
    net = getattr(est, "network", est if "search" in name else None)
    seen = count_passes(net) if net is not None else {"rows": 0, "proposer_rows": 0}
    fails = steps = 0
    secs = 0.0
    for q in seqs:
        r = run_sequence(est, q, skip=skip, progress=False)
        err = se2.relative(se2.relative(r.ref_poses[:-1], r.ref_poses[1:]), r.est_rel)
        f = failed_steps(err, r.flagged)
        fails, steps, secs = fails + int(f.sum()), steps + len(f), secs + r.seconds
    print(f"{data} {split} every {skip}: {name}: failed {fails} of {steps} ({100 * fails / steps:.2f} %), "
          f"{1e3 * secs / steps:.2f} ms/pair, passes {seen['rows'] / steps:.2f} + {seen['proposer_rows'] / steps:.2f} "
          f"(its proposer); load {os.getloadavg()[0]:.2f}", flush=True)
