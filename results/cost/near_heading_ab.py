"""The keyframe hybrids with their fallback's coarse stage searching the headings near the answer so far first (the
presets' `fallback_turn_deg`, shipped) against the same hybrid without it (0): the answers that moved, failed steps and
the time a pair, taking turns in one process (ROUNDS rounds, each over the whole test split; 2 threads).
python results/cost/near_heading_ab.py DATA ROUNDS [PRESET ...]"""

import os
import sys
import time

import numpy as np
import torch

from baselines.methods import csm_coarse_to_fine, hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.report import machine_info

data, rounds = sys.argv[1], int(sys.argv[2])
presets = sys.argv[3:] or ["keyframe-wide"]
torch.set_num_threads(2)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
seqs = load_sequences([data], "test")
checkpoint = {"keyframe-coarse": "pretrained-coarse"}
rows = {f"{p} turn {t:g}": (lambda p=p, t=t: hybrid(checkpoint.get(p, "pretrained"), preset=p, fallback_turn_deg=t))
        for p in presets for t in (0.0, 5.0)}
rows["csm-wide"] = lambda: csm_coarse_to_fine(preset="wide", name="csm-wide")
times: dict[str, list[float]] = {k: [] for k in rows}
answers: dict[str, np.ndarray] = {}
for r in range(rounds):
    order = list(rows)[r % len(rows):] + list(rows)[:r % len(rows)]
    for name in order:
        est = rows[name]()
        t = time.perf_counter()
        e = evaluate(est, seqs, progress=False)
        times[name].append(1e3 * (time.perf_counter() - t) / e.summary["steps"])
        answers[name] = np.concatenate([s.est_rel for s in e.results])
        if r == 0:
            print(f"{name}: failed {round(e.summary['fail_rate'] * e.summary['steps'])} of {e.summary['steps']}, seg10 "
                  f"{e.summary['seg10_trans_pct']:.2f} %" + (f" | {est.counts_note()}" if hasattr(est, "counts_note") else ""),
                  flush=True)
for p in presets:
    a, b = answers[f"{p} turn 0"], answers[f"{p} turn 5"]
    print(f"{p}: {int(np.sum(np.any(np.abs(a - b) > 1e-9, axis=1)))} of {len(a)} answers moved with the near-heading search")
for name, ts in times.items():
    print(f"{name}: ms a pair by round {', '.join(f'{x:.2f}' for x in ts)}; median {np.median(ts):.2f} "
          f"(x{np.median(np.array(ts) / np.array(times['csm-wide'])):.2f} csm-wide, median of the rounds' ratios)")
print(f"load {os.getloadavg()[0]:.2f}")
