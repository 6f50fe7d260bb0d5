"""Whether the small window itself tells the keyframe hybrid's unsure proposals that the wide matcher fixes (a failed
step, > 0.2 m or 5 deg from the reference, that the wide answer is not) from those it only confirms: the small window's
largest positional standard deviation, its heading standard deviation, and its score over the recent pairs' median.
python results/cost/arbitration_features.py DATA"""

import statistics
import sys

import numpy as np

import baselines.hybrid as hyb
from baselines.methods import hybrid
from gridodom import se2
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

seqs = load_sequences([sys.argv[1]], "test")
est = hybrid("pretrained", preset="keyframe-wide")
arbitrate, ask, small = est._arbitrate, est._ask_fallback, hyb.match_points
cur: dict = {}
rows = []  # (positional std m, heading std deg, score / median, fixed)


def asking(seq, i, j, guess, **kw):
    cur["wide"] = ask(seq, i, j, guess, **kw)
    return cur["wide"]


def matching(*a, **k):
    m = small(*a, **k)
    cur["score"] = m.score
    return m


def arbitrating(seq, i, j, n, poses, cov, ok):
    before, c = poses[n].copy(), cov[n].copy()
    cur["wide"] = None
    took = arbitrate(seq, i, j, n, poses, cov, ok)
    wide = cur["wide"]
    truth = se2.relative(seq.poses[i], seq.poses[j])

    def failed(p):
        e = se2.relative(truth, np.asarray(p, np.float64))
        return np.hypot(e[0], e[1]) > 0.2 or np.degrees(abs(se2.wrap_angle(e[2]))) > 5.0

    a, d, b = c[0, 0], c[1, 1], 0.5 * (c[0, 1] + c[1, 0])
    top = 0.5 * (a + d) + np.sqrt((0.5 * (a - d)) ** 2 + b * b)
    median = statistics.median(est._scores) if est._scores else np.nan
    fixed = wide is not None and wide.ok[0] and failed(before) and not failed(wide.poses[0])
    rows.append((np.sqrt(top), np.degrees(np.sqrt(c[2, 2])), cur["score"] / median, fixed))
    return took


est._ask_fallback, est._arbitrate, hyb.match_points = asking, arbitrating, matching
evaluate(est, seqs, progress=False)
hyb.match_points = small
r = np.array(rows, np.float64)
fix = r[:, 3] == 1
print(f"{sys.argv[1]}: {len(r)} arbitrations, {fix.sum()} fixes")
for name, col in (("positional std m", 0), ("heading std deg", 1), ("score / recent median", 2)):
    print(f"  {name}: fixes {np.round(np.nanpercentile(r[fix, col], [0, 50, 100]), 3)} (min / median / max); the rest "
          f"{np.round(np.nanpercentile(r[~fix, col], [10, 50, 90]), 3)} (10th / 50th / 90th percentile)")
