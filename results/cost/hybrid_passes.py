"""The 10 Hz hybrid with fewer network passes: the small exact window refines the proposal anyway.

python results/cost/hybrid_passes.py DATA SPLIT [--no-matcher] [PASSES ...]   (rows: passes, failed, seg10, ms per pair;
--no-matcher: without the csm-bnb row)
"""
import sys

from baselines.methods import csm, hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

data, split, *passes = sys.argv[1:]
matcher = "--no-matcher" not in passes
passes = [p for p in passes if p != "--no-matcher"]
seqs = load_sequences([data], split)
rows = [("csm-bnb", csm("configs/csm.yaml"))] if matcher else []
rows += [(f"hybrid-universal passes={p}", hybrid("pretrained", passes=int(p))) for p in passes or ["3", "2", "1"]]
for name, est in rows:
    s = evaluate(est, seqs, progress=False, threads=0).summary
    print(f"{data} {split:5s} {name:28s} fail {s['fail_rate']:.2%} seg10 {s['seg10_trans_pct']:.3f} % / "
          f"{s['seg10_rot_deg_per_m']:.3f} deg/m  {s['ms_per_pair']:.2f} ms/pair ({s['steps']} pairs)", flush=True)
