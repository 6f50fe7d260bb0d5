"""ms per pair of one network call by batch size (random grids; the network as NetworkEstimator runs it).
python results/cost/prototypes/batch_sizes.py CHECKPOINT [CHECKPOINT ...]
"""
import sys
import time

import numpy as np
import torch

from gridodom.odometer import NetworkEstimator

BATCHES = (12, 16, 24, 32, 64)


def ms_per_pair(est, x, batch: int, repeats: int = 5) -> float:
    """Best of ``repeats`` over calls of ``batch`` pairs covering ``x``."""
    xb = x[:batch]
    calls = max(1, len(x) // batch)
    est.predict_encoded(xb)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            est.predict_encoded(xb)
        best = min(best, (time.perf_counter() - t) / (calls * batch))
    return 1e3 * best


def main(checkpoints):
    for ck in checkpoints:
        est = NetworkEstimator.from_checkpoint(ck)
        x = np.random.default_rng(0).integers(0, 2, (128, *est.encoder.input_shape), dtype=np.uint8)
        row = ", ".join(f"{b}: {ms_per_pair(est, x, b):.3f}" for b in BATCHES)
        print(ck, torch.get_num_threads(), "ms/pair by batch", row)


if __name__ == "__main__":
    main(sys.argv[1:])
