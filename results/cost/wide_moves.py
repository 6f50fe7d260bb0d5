"""Where the keyframe hybrid asks the wide matcher and the wide answer fixes a failed step (> 0.2 m or 5 deg from the
reference, the wide one not): how far the wide answer lies from the answer it was seeded with, in heading and in
translation, by why it was asked (a short step, an unsure proposal, a best on the small window's border / a poor
score). python results/cost/wide_moves.py DATA"""

import sys

import numpy as np

from baselines.methods import hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

seqs = load_sequences([sys.argv[1]], "test")
est = hybrid("pretrained", preset="keyframe-wide")
ask, short = est._ask_fallback, est._short
last = {"short": False}
rows = []  # (kind, seeded answer failed, wide answer failed, |turn| seeded -> wide deg, metres seeded -> wide)


def was_short(pose):
    last["short"] = short(pose)
    return last["short"]


def recording(seq, i, j, guess):
    wide = ask(seq, i, j, guess)
    caller = sys._getframe(1).f_code.co_name
    kind = "unsure" if caller == "_arbitrate" else ("short step" if last["short"] else "border / poor")
    last["short"] = False
    g = np.asarray(guess, np.float64)
    if wide.ok[0] and np.all(np.isfinite(g)):
        truth = se2.relative(seq.poses[i], seq.poses[j])

        def failed(p):
            e = se2.relative(truth, np.asarray(p, np.float64))
            return np.hypot(e[0], e[1]) > 0.2 or np.degrees(abs(se2.wrap_angle(e[2]))) > 5.0

        d = se2.relative(g, wide.poses[0])
        rows.append((kind, failed(g), failed(wide.poses[0]), abs(np.degrees(se2.wrap_angle(d[2]))), np.hypot(d[0], d[1])))
    return wide


est._short, est._ask_fallback = was_short, recording
evaluate(est, seqs, progress=False)
for kind in ("short step", "unsure", "border / poor"):
    fixes = [r for r in rows if r[0] == kind and r[1] and not r[2]]
    if fixes:
        turn, dist = np.array([r[3] for r in fixes]), np.array([r[4] for r in fixes])
        print(f"{sys.argv[1]} {kind}: {sum(r[0] == kind for r in rows)} wide matches, {len(fixes)} fixes; the wide answer "
              f"turned {np.median(turn):.1f} deg (median) / {turn.max():.1f} (max) and moved {np.median(dist):.2f} / "
              f"{dist.max():.2f} m from the seeded one", flush=True)
