"""Where the keyframe hybrid asks the wide matcher, by why it asks: an escalation from the small window (a best on its
border, a poor score, a short step) or an unsure proposal (arbitration); per kind, how often the wide matcher confirms
the answer it was seeded with (within 0.1 m / 2 deg), and how often that seeded answer was a failed step (> 0.2 m or
5 deg from the reference) that the wide matcher's was not; and for the fixes, how far the wide answer turned and moved
from the seeded one. python results/cost/fallback_kinds.py DATA"""

import sys
from collections import Counter

import numpy as np

from baselines.methods import hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

seqs = load_sequences([sys.argv[1]], "test")
est = hybrid("pretrained", preset="keyframe-wide")
ask, short = est._ask_fallback, est._short
last = {"short": False}
calls = []


def was_short(pose):
    last["short"] = short(pose)
    return last["short"]


def recording(seq, i, j, guess, **kw):
    wide = ask(seq, i, j, guess, **kw)
    caller = sys._getframe(1).f_code.co_name
    kind = "unsure" if caller == "_arbitrate" else ("short step" if last["short"] else "border / poor / failed")
    if wide.ok[0] and np.all(np.isfinite(guess)):
        truth = se2.relative(seq.poses[i], seq.poses[j])

        def off(p):
            e = se2.relative(truth, np.asarray(p, np.float64))
            return np.hypot(e[0], e[1]) > 0.2 or np.degrees(abs(se2.wrap_angle(e[2]))) > 5.0

        d = se2.relative(np.asarray(guess, np.float64), wide.poses[0])
        calls.append((kind, bool(np.hypot(d[0], d[1]) < 0.1 and np.degrees(abs(d[2])) < 2.0),
                      bool(off(guess) and not off(wide.poses[0])), bool(off(wide.poses[0]) and not off(guess)),
                      abs(np.degrees(se2.wrap_angle(d[2]))), np.hypot(d[0], d[1])))
    last["short"] = False
    return wide


est._short, est._ask_fallback = was_short, recording
evaluate(est, seqs, progress=False)
n = Counter(c[0] for c in calls)
for kind in n:
    rows = [c for c in calls if c[0] == kind]
    print(f"{sys.argv[1]} {kind}: {len(rows)} wide matches, {sum(r[1] for r in rows)} confirm the seeded answer, "
          f"{sum(r[2] for r in rows)} fix a failed one, {sum(r[3] for r in rows)} break a good one", flush=True)
    fixes = [r for r in rows if r[2]]
    if fixes:
        turn, dist = np.array([r[4] for r in fixes]), np.array([r[5] for r in fixes])
        print(f"  the fixes: the wide answer turned {np.median(turn):.1f} deg (median) / {turn.max():.1f} (max) and moved "
              f"{np.median(dist):.2f} / {dist.max():.2f} m from the seeded one", flush=True)
print(est.counts_note())
