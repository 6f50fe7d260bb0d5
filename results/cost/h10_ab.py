"""The 10 Hz hybrid (`hybrid-universal`) and csm-bnb taking turns in one process (ThreadTuner, as the comparison
runs): seg10 and ms a pair. python results/cost/h10_ab.py DATA REPS"""
import os
import sys

from baselines.methods import csm, hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

seqs = load_sequences([sys.argv[1]], "test")
for _ in range(int(sys.argv[2])):
    for name in ("hybrid-universal", "csm-bnb"):
        est = hybrid("pretrained", name=name) if name != "csm-bnb" else csm("configs/csm.yaml")
        s = evaluate(est, seqs, progress=False, threads=0).summary
        print(f"{name}: seg10 {s['seg10_trans_pct']:.3f} %, {s['ms_per_pair']:.2f} ms/pair load {os.getloadavg()[0]:.2f}", flush=True)
