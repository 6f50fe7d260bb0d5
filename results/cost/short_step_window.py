"""A prototype (not shipped): the keyframe hybrid's short steps tried in a small window first. Where the hybrid's
answer is a step shorter than 0.85 x the recent median (the corridor's alias near zero motion), `keyframe-wide`
asks the wide matcher. Here a small window centred on the previous step's answer (a robot's keyframe step changes
little from one to the next) is searched first; where its answer is not short and the scans agree with it more
than with the short one, it stays and the wide matcher is not asked. Failed steps, seg10 and ms a pair, the shipped
hybrid, the prototype and the wide matcher taking turns in one process (blocks of 128 pairs, rotating order).

python results/cost/short_step_window.py DATA
"""
import os
import sys
import time

import numpy as np
import torch

import baselines.hybrid as hyb
from baselines.csm.matcher import lattice_step, match_points, on_border
from baselines.methods import csm_coarse_to_fine, hybrid
from gridodom.agreement import scan_agreement
from gridodom.cli import load_sequences
from gridodom.evaluation import Estimates, evaluate
from gridodom.report import machine_info

torch.set_num_threads(2)
m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
seqs = load_sequences([sys.argv[1]], "test")
step_size = hyb._step_size


def prototype():
    est = hybrid("pretrained", name="short-window", preset="keyframe-wide")
    ask, short = est._ask_fallback, est._short
    state = {"short": False, "last": None, "kept": 0, "asked": 0}

    def was_short(pose):
        state["short"] = short(pose)
        return state["short"]

    def asking(seq, i, j, guess, **kw):
        if state["short"] and state["last"] is not None and np.all(np.isfinite(guess)):
            state["short"] = False
            points = hyb._PreparedScans(seq, est.matcher)
            ref, qry = points.reference(i), points.query(j)
            step = lattice_step(qry, est.matcher)
            size = (est.max_window_m, est.max_window_deg, float(np.degrees(est.angular_step_factor * step)))
            w = match_points(ref, qry, est._snap(state["last"], step), est._small, size)
            for _ in range(est.max_walks):
                if not (w.ok and on_border(w)):
                    break
                w = match_points(ref, qry, w.lattice_pose, est._small, size)
            if w.ok and not on_border(w) and not short(w.pose):
                agree = scan_agreement(seq.ranges[[i]], seq.angles[[i]], seq.ranges[[j]], seq.angles[[j]],
                                       np.stack([np.asarray(guess, np.float64), w.pose])[:, None])[:, 0]
                if agree[1] > agree[0]:
                    state["kept"] += 1
                    return Estimates(w.pose[None], w.covariance[None], np.ones(1, bool))
        state["short"] = False
        state["asked"] += 1
        return ask(seq, i, j, guess, **kw)

    est._short, est._ask_fallback = was_short, asking
    est.state = state
    return est




def accepted_step(pose):
    """``_step_size``, remembering the pose of each step the hybrid accepted (not of the candidates ``_short``
    sizes)."""
    if sys._getframe(1).f_code.co_name != "_short":
        rows["short-window"].state["last"] = np.asarray(pose, np.float64).copy()
    return step_size(pose)


hyb._step_size = accepted_step
rows = {"keyframe-wide": hybrid("pretrained", name="keyframe-wide", preset="keyframe-wide"),
        "short-window": prototype(), "csm-bnb-wide": csm_coarse_to_fine(preset="wide", name="csm-bnb-wide")}
for name, est in rows.items():
    s = evaluate(est, seqs, progress=False).summary
    extra = (f"; wide matcher asked {est.state['asked']} times, the small window kept {est.state['kept']} short steps"
             if name == "short-window" else "")
    print(f"{sys.argv[1]} {name}: failed {round(s['fail_rate'] * s['steps'])} of {s['steps']}, seg10 "
          f"{s['seg10_trans_pct']:.2f} %{extra}", flush=True)
seq = seqs[0]
n = len(seq) - 1
took = {k: 0.0 for k in rows}
for b, s in enumerate(range(0, n, 128)):
    names = list(rows)
    for name in names[b % 3:] + names[:b % 3]:
        t = time.perf_counter()
        rows[name].estimate(seq, np.arange(s, min(s + 128, n)), np.arange(s + 1, min(s + 129, n + 1)))
        took[name] += time.perf_counter() - t
print(f"{sys.argv[1]} taking turns, {n} pairs, load {os.getloadavg()[0]:.2f}: " + "; ".join(
    f"{k} {1e3 * v / n:.2f} ms (x{v / took['csm-bnb-wide']:.2f})" for k, v in took.items()), flush=True)
