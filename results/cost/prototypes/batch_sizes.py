"""ms per pair of one network call by batch size (random grids; the network as NetworkEstimator runs it).
python results/cost/prototypes/batch_sizes.py CHECKPOINT [CHECKPOINT ...]
"""
import time, numpy as np, torch, sys
from gridodom.odometer import NetworkEstimator
for ck in sys.argv[1:]:
    est = NetworkEstimator.from_checkpoint(ck)
    x = np.random.randint(0, 2, (128, *est.encoder.input_shape)).astype(np.uint8)
    row = []
    for b in (12, 16, 24, 32, 64):
        xb = x[:b]; est.predict_encoded(xb); best = 1e9
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(max(1, 128 // b)): est.predict_encoded(xb)
            best = min(best, (time.perf_counter() - t) / (max(1, 128 // b) * b))
        row.append(f"{b}: {1e3*best:.3f}")
    print(ck, torch.get_num_threads(), "ms/pair by batch", ", ".join(row))
