"""How the encoded uint8 grids become the network's float channels-last input, in place (3 passes over 240 pairs of
a simulated val trajectory, each variant run 3 times interleaved, the best kept): conversion then layout in one
copy (PyTorch's ``to(dtype, memory_format)``), through two buffers kept between calls, or NCHW as it is.
python results/cost/prototypes/input_copies.py CHECKPOINT [CHECKPOINT ...]
"""
import time, numpy as np, torch, sys
from gridodom.odometer import NetworkEstimator, split_output
from gridodom.io import load_dataset
ds = load_dataset("data/sim-default"); s = ds.load(ds.names("val")[0])
M = 240
r0, a0, r1, a1 = s.ranges[:M], s.angles[:M], s.ranges[1:M+1], s.angles[1:M+1]
def make(variant):
    def predict(self, x):
        t = torch.from_numpy(np.ascontiguousarray(x))
        with torch.inference_mode():
            if variant == "cl-then-float":
                t = t.contiguous(memory_format=torch.channels_last).to(self.dtype)
            elif variant == "float-then-cl":
                t = t.to(self.dtype).contiguous(memory_format=torch.channels_last)
            elif variant == "one-op":
                t = t.to(dtype=self.dtype, memory_format=torch.channels_last)
            elif variant == "nchw":
                t = t.to(self.dtype)
            elif variant == "buffers":
                key = tuple(t.shape)
                if getattr(self, "_bk", None) != key:
                    self._bk = key
                    self._fb = torch.empty(key, dtype=self.dtype)
                    self._cb = torch.empty(key, dtype=self.dtype).contiguous(memory_format=torch.channels_last)
                self._fb.copy_(t)
                t = self._cb.copy_(self._fb)
            out = self.net(t).float()
        mean, params = split_output(out, self.uncertainty)
        return mean.numpy().astype(np.float64), params.numpy().astype(np.float64)
    return predict
for ck in sys.argv[1:]:
    for bs in (24,):
        est = NetworkEstimator.from_checkpoint(ck, passes=3, batch_size=bs)
        res = {}
        for rep in range(3):
            for v in ("one-op", "buffers", "nchw", "one-op", "buffers"):
                est.predict_encoded = make(v).__get__(est)
                est.estimate_pairs(r0, a0, r1, a1)
                t = time.perf_counter(); est.estimate_pairs(r0, a0, r1, a1)
                res.setdefault(v, []).append(1e3 * (time.perf_counter() - t) / M / 3)
        print(ck, "batch", bs, "ms per pass-pair (best of 3):", {k: round(min(v), 3) for k, v in res.items()})
