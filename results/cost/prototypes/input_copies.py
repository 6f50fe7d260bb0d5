"""How the encoded uint8 grids become the network's float channels-last input, in place (3 passes over 240 pairs of
a simulated val trajectory, each variant run 3 times interleaved, the best kept): layout then conversion (as until
2026-12-22), conversion then layout, both in one copy (PyTorch's ``to(dtype, memory_format)``), NCHW as it is, or
through two buffers kept between calls (``NetworkEstimator._network_input`` since).
python results/cost/prototypes/input_copies.py CHECKPOINT [CHECKPOINT ...]
"""
import sys
import time

import numpy as np
import torch

from gridodom.io import load_dataset
from gridodom.models import split_output
from gridodom.odometer import NetworkEstimator

CL = torch.channels_last
VARIANTS = {
    "cl-then-float": lambda est, t: t.contiguous(memory_format=CL).to(est.dtype),
    "float-then-cl": lambda est, t: t.to(est.dtype).contiguous(memory_format=CL),
    "one-op": lambda est, t: t.to(dtype=est.dtype, memory_format=CL),
    "nchw": lambda est, t: t.to(est.dtype),
    "buffers": lambda est, t: est._network_input(t),
}


def predictor(variant):
    def predict(self, x):
        with torch.inference_mode():
            out = self.net(VARIANTS[variant](self, torch.from_numpy(np.ascontiguousarray(x)))).float()
        mean, params = split_output(out, self.uncertainty)
        return mean.numpy().astype(np.float64), params.numpy().astype(np.float64)
    return predict


def main(checkpoints, pairs: int = 240, passes: int = 3):
    ds = load_dataset("data/sim-default")
    s = ds.load(ds.names("val")[0])
    r0, a0, r1, a1 = s.ranges[:pairs], s.angles[:pairs], s.ranges[1:pairs + 1], s.angles[1:pairs + 1]
    for ck in checkpoints:
        est = NetworkEstimator.from_checkpoint(ck, passes=passes, batch_size=24)
        best = {}
        for _ in range(3):
            for v in VARIANTS:
                est.predict_encoded = predictor(v).__get__(est)
                est.estimate_pairs(r0, a0, r1, a1)
                t = time.perf_counter()
                est.estimate_pairs(r0, a0, r1, a1)
                best[v] = min(best.get(v, np.inf), 1e3 * (time.perf_counter() - t) / pairs / passes)
        print(ck, "batch 24 ms per pass-pair (best of 3):", {k: round(v, 3) for k, v in best.items()})


if __name__ == "__main__":
    main(sys.argv[1:])
