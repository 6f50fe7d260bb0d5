"""In-process A/B of the keyframe search's passes: pairs drawn channels-last with scan 2 through the estimate (the
grid encoder's ``encode_channels_last``) against the path before it (scan 2 moved in polar form first, the pair drawn
(N, C, S, S), then copied to the dtype and to channels-last), in interleaved chunks of 20 pairs so that the machine's
drift falls on both alike. python results/cost/draw_ab.py LOG PAIRS (no previous-step guesses: estimate_pairs)."""

import sys
import time
import warnings

import torch

from data_tools.readers import read_input
from gridodom.odometer import NetworkEstimator
from gridodom.presets import network_preset

warnings.simplefilter("ignore")
torch.set_num_threads(2)
(seq,) = read_input(sys.argv[1])[:1]
n, chunk = int(sys.argv[2]), 20
est = NetworkEstimator.from_checkpoint("pretrained", precision="auto", **network_preset("keyframe-search"))
prop = est.proposer_network()


class Before:
    """The encoder without ``encode_channels_last``: the estimator's fallback path."""

    def __init__(self, enc):
        self._e = enc

    def __getattr__(self, k):
        if k == "encode_channels_last":
            raise AttributeError(k)
        return getattr(self._e, k)


encoders = {id(e): e.encoder for e in (est, prop)}


def use(before: bool) -> None:
    for e in (est, prop):
        e.encoder = Before(encoders[id(e)]) if before else encoders[id(e)]
        e._buf = None


r, a = seq.ranges, seq.angles
t = {False: 0.0, True: 0.0}
for before in (True, False):
    use(before)
    est.estimate_pairs(r[:8], a[:8], r[1:9], a[1:9])  # warm-up
for s in range(0, n, chunk):
    sl0, sl1 = slice(s, s + chunk), slice(s + 1, s + 1 + chunk)
    for before in ((False, True) if (s // chunk) % 2 else (True, False)):
        use(before)
        t0 = time.perf_counter()
        est.estimate_pairs(r[sl0], a[sl0], r[sl1], a[sl1])
        t[before] += time.perf_counter() - t0
print(f"before {1000 * t[True] / n:.2f} ms/pair, drawn channels-last {1000 * t[False] / n:.2f} ms/pair, "
      f"ratio {t[False] / t[True]:.3f}")
