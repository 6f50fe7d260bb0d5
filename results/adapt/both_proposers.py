"""The held-out last 30 % of a keyframe log (``gridodom adapt``'s ``--holdout 0.3``): a network behind a proposer,
each row NETWORK+PROPOSER (checkpoints), the keyframe-search preset. python results/adapt/both_proposers.py LOG ROW..."""

import os
import sys
import warnings

from baselines.methods import network
from data_tools.readers import read_input
from gridodom.commands.adapt import split_holdout
from gridodom.evaluation import evaluate
from gridodom.speed import count_passes

warnings.simplefilter("ignore")
log, rows = sys.argv[1], sys.argv[2:]
_, rest = split_holdout(read_input(log), 0.3)
for row in rows:
    main, prop = row.split("+")
    est = network(main, preset="keyframe-search", precision="auto", proposer=prop)
    seen = count_passes(est)
    s = evaluate(est, rest, progress=False, threads=2).summary
    print(f"{os.path.basename(log)} {row}: failed {100 * s['fail_rate']:.2f} % ({round(s['fail_rate'] * s['steps'])} "
          f"of {s['steps']}), seg10 {s['seg10_trans_pct']:.2f} %, {s['ms_per_pair']:.2f} ms/pair, "
          f"{seen['rows'] / s['steps']:.2f} + {seen['proposer_rows'] / s['steps']:.1f} passes; "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
