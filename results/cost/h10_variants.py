"""The 10 Hz hybrid's network passes, chosen on more simulated worlds: rows K+M (K passes of the coarse network,
then M of the shipped one) against csm-bnb, pooled seg10 and each world's.

python results/cost/h10_variants.py DATA SPLIT ROW...   ROW: K+M or csm-bnb
(csm-bnb's rows are kept in runs/h10-variants/, by data set and split: it takes ~50 ms a pair on the simulator)
"""
import json
import os
import sys
from pathlib import Path

from baselines.methods import csm, hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

data, split, *rows = sys.argv[1:]
seqs = load_sequences([data], split)
keep = Path("runs/h10-variants")
keep.mkdir(parents=True, exist_ok=True)
for row in rows:
    cached = keep / f"{Path(data).name}-{split}-{row}.json"
    if row == "csm-bnb" and cached.exists():
        s, per = json.loads(cached.read_text())
    else:
        if row == "csm-bnb":
            est = csm("configs/csm.yaml")
        else:
            k, m = (int(x) for x in row.split("+"))
            est = hybrid("pretrained", name=row, passes=m, proposer_passes=k) if k else hybrid("pretrained", passes=m)
        ev = evaluate(est, seqs, progress=False, threads=0)
        s = ev.summary
        per = {r["name"]: r["seg10_trans_pct"] for r in ev.rows}
        if row == "csm-bnb":
            cached.write_text(json.dumps([s, per]))
    worlds = " ".join(f"{v:.2f}" for v in per.values())
    print(f"{Path(data).name} {split} {row:8s} seg10 {s['seg10_trans_pct']:.3f} % / {s['seg10_rot_deg_per_m']:.3f} deg/m, "
          f"fail {s['fail_rate']:.2%}, {s['ms_per_pair']:.2f} ms/pair, load {os.getloadavg()[0]:.2f} | {worlds}", flush=True)
