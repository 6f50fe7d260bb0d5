"""The network alone (`keyframe-search`) with other weights in its score of the candidate answers: the scans'
agreement (`agree_weight`), the distance from the previous step's answer (`motion_weight`), the answers the screen keeps
(`screen_keep`), or the agreement counted at other tolerances (the mean over them in place of the 0.2 m one).
Failed steps and seg10 over the test split.

python results/cost/search_weights.py DATA AGREE:MOTION:KEEP ...     e.g. 50:5:3 (the preset) 100:5:3
python results/cost/search_weights.py DATA --tolerances T[,T...] ...  e.g. 0.2 (the preset) 0.05,0.2
"""

import sys

import gridodom.odometer as odometer
from baselines.methods import network
from gridodom.agreement import scan_agreement
from gridodom.cli import load_sequences
from gridodom.evaluation import evaluate

data, specs = sys.argv[1], sys.argv[2:]
tolerances = bool(specs) and specs[0] == "--tolerances"
seqs = load_sequences([data], "test")
for spec in specs[1:] if tolerances else specs:
    if tolerances:
        tols = [float(t) for t in spec.split(",")]

        def agreement(r0, a0, r1, a1, poses, tols=tols):
            return sum(scan_agreement(r0, a0, r1, a1, poses, tol_m=t) for t in tols) / len(tols)

        odometer.scan_agreement = agreement
        est = network("pretrained", preset="keyframe-search")
    else:
        agree, motion, keep = (float(x) for x in spec.split(":"))
        est = network("pretrained", preset="keyframe-search", agree_weight=agree, motion_weight=motion,
                      screen_keep=int(keep))
    s = evaluate(est, seqs, progress=False).summary
    print(f"{data} {'tolerances ' if tolerances else 'agree:motion:keep '}{spec}: failed "
          f"{round(s['fail_rate'] * s['steps'])} of {s['steps']}, seg10 {s['seg10_trans_pct']:.2f} %", flush=True)
