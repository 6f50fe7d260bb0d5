"""Prototype, not shipped: the keyframe hybrid's short-step and unsure wide matches with the coarse stage searching
only the headings within +-DEG of the answer so far (snapped to the coarse lattice, so its candidates are a subset of
the full coarse window's), exhaustively or by branch and bound; a best on that heading border asks the full wide
matcher as before. Against the plain hybrid, taking turns in one process (pipeline off): failed steps, ms a pair
spent in wide matches, pairs whose answer moved. python results/cost/narrow_heading.py DATA DEG exhaustive|bnb"""

import dataclasses
import os
import sys
import time

import numpy as np

from baselines.csm.matcher import match_points, on_border, scan_points
from baselines.methods import hybrid
from gridodom.cli import load_sequences
from gridodom.evaluation import Estimates, evaluate
from gridodom.report import machine_info

data, deg, method = sys.argv[1], float(sys.argv[2]), sys.argv[3]
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); load {os.getloadavg()[0]:.2f}", flush=True)
seqs = load_sequences([data], "test")


def run(narrow: bool):
    est = hybrid("pretrained", preset="keyframe-wide", pipeline=False, fallback_turn_deg=0.0)
    wide, ask, short = est.fallback, est._ask_fallback, est._short
    last = {"short": False}
    spent = {"s": 0.0, "narrowed": 0, "widened": 0}

    def was_short(pose):
        last["short"] = short(pose)
        return last["short"]

    def narrowed(seq, i, j, guess):
        cfg = dataclasses.replace(wide.coarse.config, method=method)
        step = np.radians(cfg.angular_step_deg)
        ref = scan_points(seq.scan(i), cfg, query=False)
        qry = scan_points(seq.scan(j), cfg, query=True)
        first = match_points(ref, qry, np.array([0.0, 0.0, np.round(guess[2] / step) * step]), cfg,
                             size=(cfg.linear_window_m, deg), prior=wide.coarse.prior(seq, i, j), covariance=False,
                             seed=guess)
        k = first.lattice_index[0] - first.window.angular_steps if first.ok else 0
        if first.ok and on_border(first) and abs(k) == first.window.angular_steps:
            spent["widened"] += 1
            return None
        spent["narrowed"] += 1
        pose, cov, ok = wide.settle(seq, i, j, first)
        return Estimates(pose[None], cov[None], np.array([ok]))

    def asking(seq, i, j, guess, **kw):
        t = time.perf_counter()
        caller = sys._getframe(1).f_code.co_name
        out = None
        if narrow and (caller == "_arbitrate" or last["short"]) and np.all(np.isfinite(guess)):
            out = narrowed(seq, i, j, np.asarray(guess, np.float64))
        if out is None:
            out = ask(seq, i, j, guess, **kw)
        last["short"] = False
        spent["s"] += time.perf_counter() - t
        return out

    est._short, est._ask_fallback = was_short, asking
    result = evaluate(est, seqs, progress=False)
    return result, spent


for rnd in range(2):
    (a, sa), (b, sb) = run(False), run(True)
    n = a.summary["steps"]
    pa = np.concatenate([r.est_rel for r in a.results])
    pb = np.concatenate([r.est_rel for r in b.results])
    moved = int(np.sum(np.any(np.abs(pa - pb) > 1e-6, axis=1)))
    print(f"{data} round {rnd}: plain failed {round(a.summary['fail_rate'] * n)}, wide {1e3 * sa['s'] / n:.2f} ms a pair | "
          f"+-{deg:g} deg {method}: failed {round(b.summary['fail_rate'] * n)}, wide {1e3 * sb['s'] / n:.2f} ms a pair "
          f"({sb['narrowed']} narrowed, {sb['widened']} widened); {moved} of {n} answers moved; "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
