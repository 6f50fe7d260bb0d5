"""10 Hz: the coarse network's passes first, the universal network's after (a prototype, by patching).
python results/cost/proposer_study.py DATA SPLIT ROW...   ROW: alone|K|M|KP[|KC] or hybrid|K|M or csm-bnb
K coarse passes from zero motion, then M universal passes; KP the keyframe match's
passes (universal), after KC coarse ones."""

import os
import sys

from baselines.methods import csm, hybrid, network
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate
from gridodom.odometer import NetworkEstimator
from gridodom.report import machine_info
from gridodom.speed import count_passes

m = machine_info()
print(f"# {m['cpu']} ({', '.join(m['cpu_flags'])}); threads 2; load {os.getloadavg()[0]:.2f}", flush=True)
data, split = sys.argv[1:3]
seqs = load_sequences([data], split)
coarse = NetworkEstimator.from_checkpoint("pretrained-coarse", precision="auto")


def patched(est, k, kc=0):
    plain, plain_refine = est._refined, est.refine_pairs

    def refined(r0, a0, r1, a1, start=None, passes=None):
        if start is None and k:
            start, _ = coarse._refined(r0, a0, r1, a1, None, k)
        return plain(r0, a0, r1, a1, start, passes)

    def refine_pairs(r0, a0, r1, a1, start, passes=None):  # the keyframe matches: kc coarse passes first
        if kc:
            start, _ = coarse.refine_pairs(r0, a0, r1, a1, start, kc)
        return plain_refine(r0, a0, r1, a1, start, passes)

    est._refined, est.refine_pairs = refined, refine_pairs
    return est


for row in sys.argv[3:]:
    kind, *nums = row.split("|")
    if kind == "csm-bnb":
        est, net = csm("configs/csm.yaml"), None
    elif kind == "alone":
        k, mm, kp, kc = [*map(int, nums), 0][:4]
        net = est = patched(network("pretrained", precision="auto", passes=mm, keyframe_passes=kp), k, kc)
    else:
        k, mm = map(int, nums)
        est = hybrid("pretrained", passes=mm)
        net = patched(est.network, k)
    seen = count_passes(net) if net is not None else {"rows": 0}
    seen_c = count_passes(coarse)
    s = evaluate(est, seqs, progress=False, threads=2).summary
    print(f"{data} {split} {row}: failed {100 * s['fail_rate']:.1f} %, seg10 {s['seg10_trans_pct']:.2f} % / "
          f"{s['seg10_rot_deg_per_m']:.3f} deg/m, {s['ms_per_pair']:.2f} ms/pair, universal "
          f"{seen['rows'] / s['steps']:.1f} + coarse {seen_c['rows'] / s['steps']:.1f} passes/pair; "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
