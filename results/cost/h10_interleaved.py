"""The 10 Hz hybrid's variants and csm-bnb taking turns, per block of 256 pairs (rotating order, fixed 2 threads):
ms a pair and the median ratio to csm-bnb over the blocks.

python results/cost/h10_interleaved.py DATA SPLIT PAIRS ROW...   ROW: NAME or NAME:key=value,key=value (hybrid
keywords). BASE=wide: the wide matcher (csm-bnb-wide) is the row the others are divided by, for keyframe logs
"""
import os
import sys
import time

import numpy as np

from baselines.methods import csm, csm_coarse_to_fine, hybrid
from gridodom.cli import load_sequences
from gridodom.threads import set_cpu_threads

data, split, pairs, *rows = sys.argv[1:]
seq = load_sequences([data], split)[0]
n = min(len(seq) - 1, int(pairs))
prev, cur = np.arange(n), np.arange(1, n + 1)
base = "csm-bnb-wide" if os.environ.get("BASE") == "wide" else "csm-bnb"
ests = {base: csm_coarse_to_fine(preset="wide") if base == "csm-bnb-wide" else csm("configs/csm.yaml")}
for row in rows:
    name, _, args = row.partition(":")
    kw = dict(a.split("=") for a in args.split(",") if a)
    kw = {k: (v if k == "preset" else float(v) if "." in v else int(v)) for k, v in kw.items()}
    ests[name] = hybrid("pretrained", name=name, **kw)
for e in ests.values():
    e.estimate(seq, prev[:64], cur[:64])
names = list(ests)
total = dict.fromkeys(names, 0.0)
ratios = []
for b, s in enumerate(range(0, n, 256)):
    took = {}
    for name in names[b % len(names):] + names[:b % len(names)]:
        set_cpu_threads(2)
        if hasattr(ests[name], "_sequence"):
            ests[name]._sequence = None
        t = time.perf_counter()
        ests[name].estimate(seq, prev[s:s + 256], cur[s:s + 256])
        took[name] = time.perf_counter() - t
        total[name] += took[name]
    ratios.append([took[k] / took[base] for k in names])
med = np.median(np.array(ratios), axis=0)
print(f"{os.path.basename(data)} {split}, {n} pairs, load {os.getloadavg()[0]:.2f}: " + "; ".join(
    f"{k} {1e3 * total[k] / n:.2f} ms (x{r:.3f})" for k, r in zip(names, med)), flush=True)
