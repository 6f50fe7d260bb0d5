"""What the keyframe hybrid's guards buy: the coarse network's chosen lean hybrid with the short-step guard and the
arbitration each switched off, per step failed or not; the steps each guard fixes and breaks. Reference poses are read
only to score. python results/cost/hybrid_guards.py data/carmen/intel"""
import sys

import numpy as np
from lite_study import build  # this folder's study runner (the script's folder is on the path)

from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.metrics import failed_steps

data = sys.argv[1]
seqs = load_sequences([data], "test")
base = "hybrid:keyframe-lean;passes=2;arbitrate_window_m=0.25"
rows = {"both": base, "no short guard": base + ";escalate_short_factor=0.0",
        "no arbitration": base.replace("arbitrate_window_m=0.25", "arbitrate_window_m=0.0"),
        "neither": base.replace("arbitrate_window_m=0.25", "arbitrate_window_m=0.0") + ";escalate_short_factor=0.0"}
out = {}
for k, row in rows.items():
    est, _ = build("runs/gridnet-coarse-long", row)
    ev = evaluate(est, seqs, progress=False, threads=2)
    r = ev.results[0]
    ref = se2.relative_steps(r.ref_poses)
    e = se2.relative(ref, r.est_rel)
    fail = failed_steps(e)
    out[k] = fail
    print(f"{k}: failed {fail.sum()}, {ev.summary['ms_per_pair']:.2f} ms; {est.counts_note()}", flush=True)
for k in ["no short guard", "no arbitration", "neither"]:
    print(f"{k} vs both: fixed by the guard(s) {np.sum(out[k] & ~out['both'])}, broken by them {np.sum(~out[k] & out['both'])}")
