"""The keyframe hybrid (`keyframe-wide`) and the wide matcher taking turns in one process: failed steps and ms a
pair. TH=0 (the ThreadTuner, as the comparison runs) or TH=N threads. python results/cost/wide_ab.py DATA REPS"""
import os
import sys

import torch

from baselines.methods import csm_coarse_to_fine, hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

torch.set_num_threads(2)
data, reps = sys.argv[1], int(sys.argv[2])
seqs = load_sequences([data], "test")
for _ in range(reps):
    for name in ("keyframe-wide", "csm-wide"):
        est = hybrid("pretrained", name=name, preset="keyframe-wide") if name != "csm-wide" else csm_coarse_to_fine(preset="wide")
        s = evaluate(est, seqs, progress=False, threads=int(os.environ.get("TH", "-1")) if os.environ.get("TH") else None).summary
        print(f"{data} {name}: failed {round(s['fail_rate'] * s['steps'])}, {s['ms_per_pair']:.2f} ms/pair load {os.getloadavg()[0]:.2f}", flush=True)
