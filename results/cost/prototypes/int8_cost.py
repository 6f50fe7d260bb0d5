"""Is an int8 pass of the shipped network cheaper on this CPU, and does it answer the same? Timed and compared.

The shipped network (BatchNorm folded, as ``NetworkEstimator`` runs it) at fp32 against the same network
quantized statically (PyTorch's eager-mode post-training quantization: conv + ReLU and linear + ReLU fused,
per-channel weights, activations calibrated on real pairs). Calibrated on pairs of ``--calibrate`` (a log),
compared on the pairs of ``--compare`` (another log): the standardised outputs' difference and the answers'
difference in cm and degrees, one pass from zero motion. Timed at the batch sizes the searches run.
python results/cost/prototypes/int8_cost.py --calibrate data/logs/intel-corrected.log.gz \
    --compare data/logs/aces-corrected.log.gz
"""
import argparse
import copy
import time

import numpy as np
import torch
from torch import nn
from torch.ao import quantization as tq

from data_tools.readers import read_input
from gridodom.odometer import NetworkEstimator
from gridodom.report import machine_info


class Int8Grid(nn.Module):
    """The folded gridnet with quant / dequant stubs around the trunk and the FC head (the small output layers
    stay fp32)."""

    def __init__(self, net):
        super().__init__()
        self.quant = tq.QuantStub()
        convs = [m for m in net.trunk.modules() if isinstance(m, nn.Conv2d)]
        self.trunk = nn.Sequential(*[nn.Sequential(c, nn.ReLU()) for c in convs])
        lin = [m for m in net.head.modules() if isinstance(m, nn.Linear)]
        assert len(lin) == 1
        self.flat = nn.Flatten()
        self.head = nn.Sequential(lin[0], nn.ReLU())
        self.dequant = tq.DeQuantStub()
        self.out, self.unc = net.out, net.unc

    def forward(self, x):
        h = self.dequant(self.head(self.flat(self.trunk(self.quant(x.float())))))
        return torch.cat([self.out(h), self.unc(h)], 1)

    def fuse(self):
        for block in self.trunk:
            tq.fuse_modules(block, ["0", "1"], inplace=True)
        tq.fuse_modules(self.head, ["0", "1"], inplace=True)


def pairs_of(path, n, stride=1):
    seq = read_input(path)[0]
    idx = np.arange(0, min(len(seq.ranges) - 1, n * stride), stride)
    return seq.ranges[idx], seq.angles[idx], seq.ranges[idx + 1], seq.angles[idx + 1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calibrate", required=True)
    ap.add_argument("--compare", required=True)
    ap.add_argument("--pairs", type=int, default=256)
    ap.add_argument("--engine", default="fbgemm")
    args = ap.parse_args()
    m = machine_info()
    print(f"{m['cpu']} ({', '.join(m['cpu_flags'])}), {torch.get_num_threads()} threads, engine {args.engine}")
    torch.backends.quantized.engine = args.engine
    est = NetworkEstimator.from_pretrained()
    enc = est.encoder
    fp32 = est.net
    q = Int8Grid(copy.deepcopy(fp32).to(memory_format=torch.contiguous_format)).eval()
    q.fuse()
    q.qconfig = tq.get_default_qconfig(args.engine)
    q.out.qconfig = q.unc.qconfig = None
    tq.prepare(q, inplace=True)
    cal = enc.encode(*pairs_of(args.calibrate, args.pairs, stride=2))
    with torch.inference_mode():
        for s in range(0, len(cal), 32):
            q(torch.from_numpy(cal[s:s + 32]))
    tq.convert(q, inplace=True)

    x = torch.from_numpy(enc.encode(*pairs_of(args.compare, args.pairs)))
    with torch.inference_mode():
        a = fp32(x.contiguous(memory_format=torch.channels_last)).numpy()
        b = q(x).numpy()
    d = np.abs(a[:, :3] - b[:, :3])
    pa, _ = est.outputs_to_estimates(a[:, :3].astype(np.float64), a[:, 3:].astype(np.float64))
    pb, _ = est.outputs_to_estimates(b[:, :3].astype(np.float64), b[:, 3:].astype(np.float64))
    dp = np.abs(pa - pb)
    print(f"  {len(x)} pairs of {args.compare}: standardised |diff| mean {d.mean():.4f} max {d.max():.4f}; "
          f"answers differ by median {100 * np.median(np.hypot(dp[:, 0], dp[:, 1])):.2f} cm / "
          f"{np.degrees(np.median(dp[:, 2])):.3f} deg, 95th pct "
          f"{100 * np.percentile(np.hypot(dp[:, 0], dp[:, 1]), 95):.2f} cm / "
          f"{np.degrees(np.percentile(dp[:, 2], 95)):.3f} deg")
    with torch.inference_mode():
        for batch in (1, 8, 33, 64):
            xb = x[:batch]
            xc = xb.contiguous(memory_format=torch.channels_last)
            row = []
            for name, fn in (("fp32", lambda xc=xc: fp32(xc)), ("int8", lambda xb=xb: q(xb))):
                fn()
                best = 1e9
                for _ in range(5):
                    t = time.perf_counter()
                    for _ in range(max(1, 64 // batch)):
                        fn()
                    best = min(best, (time.perf_counter() - t) / (max(1, 64 // batch) * batch))
                row.append(f"{name} {1e3 * best:.3f} ms/pass")
            print(f"  batch {batch}: " + ", ".join(row))


if __name__ == "__main__":
    main()
