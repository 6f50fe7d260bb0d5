"""Drift of the shipped network at 10 Hz in fp32 and bf16 (counts and drift only: run beside anything).
python results/cost/precision_check.py DATA SPLIT [KEY=VALUE ...]  (search options on top of the shipped record)"""

import ast
import sys

from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.odometer import NetworkEstimator

data, split = sys.argv[1:3]
kw = {k: ast.literal_eval(v) for k, _, v in (o.partition("=") for o in sys.argv[3:])}
seqs = load_sequences([data], split)
for precision in ("fp32", "bf16"):
    est = NetworkEstimator.from_checkpoint("pretrained", precision=precision, **kw)
    s = evaluate(est, seqs, progress=False, threads=1).summary
    print(f"{data} {split} {precision} {kw or 'shipped record'}: seg10 {s['seg10_trans_pct']:.2f} % / "
          f"{s['seg10_rot_deg_per_m']:.3f} deg/m, rms {s['rms_trans_m']:.4f} m / {s['rms_rot_deg']:.3f} deg", flush=True)
