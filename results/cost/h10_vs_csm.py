"""Where the 10 Hz hybrid (every heading, 1 pass: the `stream` preset) and csm-bnb answer a pair differently (> 1 mm or
> 0.01 deg), which of the two lies nearer the reference: counts per sequence, and the differing pairs' errors.

python results/cost/h10_vs_csm.py DATA SPLIT [NAME,NAME...]
"""
import sys

import numpy as np

from baselines.methods import csm, hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

data, split, *names = sys.argv[1:]
seqs = [s for s in load_sequences([data], split) if not names or s.name in names[0].split(",")]
h = hybrid("pretrained", name="hybrid-universal", preset="stream")
c = csm("configs/csm.yaml")
for s in seqs:
    ph = evaluate(h, [s], progress=False, threads=2).results[0].est_rel
    pc = evaluate(c, [s], progress=False, threads=2).results[0].est_rel
    truth = se2.relative(s.poses[:-1], s.poses[1:])
    d = np.abs(ph - pc)
    rows = np.flatnonzero((np.hypot(d[:, 0], d[:, 1]) > 1e-3) | (np.degrees(d[:, 2]) > 0.01))
    eh = np.hypot(*(ph[rows, :2] - truth[rows, :2]).T)
    ec = np.hypot(*(pc[rows, :2] - truth[rows, :2]).T)
    print(f"{s.name}: {len(rows)} of {len(ph)} pairs differ; the hybrid nearer the reference in {int(np.sum(eh < ec))}, "
          f"csm-bnb in {int(np.sum(ec < eh))}; their errors there: hybrid median {100 * np.median(eh) if len(rows) else 0:.1f} cm, "
          f"csm-bnb {100 * np.median(ec) if len(rows) else 0:.1f} cm; " + h.counts_note(), flush=True)
