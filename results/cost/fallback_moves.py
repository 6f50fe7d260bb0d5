"""How far the wide matcher moves the keyframe hybrid's answer where it is asked (escalated and unsure pairs): the
share of its calls that land within 0.1 m / 2 deg of the answer it was seeded with. python results/cost/fallback_moves.py DATA"""

import sys

import numpy as np

from baselines.methods import hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

seqs = load_sequences([sys.argv[1]], "test")
est = hybrid("pretrained", preset="keyframe-wide")
moves = []
ask = est._ask_fallback


def recording(seq, i, j, guess, **kw):
    wide = ask(seq, i, j, guess, **kw)
    if wide.ok[0]:
        d = se2.relative(np.asarray(guess, np.float64), wide.poses[0])
        moves.append((np.hypot(d[0], d[1]), np.degrees(abs(d[2]))))
    return wide


est._ask_fallback = recording
evaluate(est, seqs, progress=False)
m = np.array(moves)
near = (m[:, 0] < 0.1) & (m[:, 1] < 2.0)
print(f"{sys.argv[1]}: {len(m)} wide matches; within 0.1 m / 2 deg of the hybrid's answer: {near.sum()} "
      f"({100 * near.mean():.0f} %); beyond 0.5 m or 10 deg: {((m[:, 0] > 0.5) | (m[:, 1] > 10)).sum()} | {est.counts_note()}")
