"""Where the keyframe hybrid's time goes (cProfile; pipeline off so the network's share shows)."""

import cProfile
import pstats
import sys

sys.path.insert(0, "results/cost")
import numpy as np
import torch
from lite_study import build

from gridodom.cli import load_sequences

torch.set_num_threads(2)
ckpt, data, row = sys.argv[1:4]
seq = load_sequences([data], "test")[0]
est, net = build(ckpt, row)
est.pipeline = False
n = len(seq) - 1
est.estimate(seq, np.arange(20), np.arange(1, 21))
pr = cProfile.Profile()
pr.enable()
est.estimate(seq, np.arange(n), np.arange(1, n + 1))
pr.disable()
st = pstats.Stats(pr)
st.sort_stats("cumulative").print_stats(35)
