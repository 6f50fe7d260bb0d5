"""What a pass costs with a narrower trunk: gridnet on the shipped input (4 x 224 x 224: 15 m and 45 m grids of both
scans) at several conv widths, untrained, BatchNorm folded, fp32: multiply-adds, ms per pass at batch 33, and
forward + backward pairs/s at batch 32 (no rasterizing). python results/cost/prototypes/widths.py
"""
import time

import torch
from torch.utils.flop_counter import FlopCounterMode

from gridodom.models import get_model, prepare_for_inference
from gridodom.report import machine_info
from gridodom.speed import rate

WIDTHS = [(16, 32, 64, 128, 256), (12, 24, 48, 96, 192), (8, 16, 32, 64, 128), (8, 16, 32, 64, 256),
          (8, 24, 48, 96, 128)]


def train_rate(net, x, steps: int = 4) -> float:
    """Forward + backward + AdamW pairs/s on the float batch ``x``."""
    net = net.train().to(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(net.parameters())

    def step():
        opt.zero_grad()
        net(x)[:, :3].abs().mean().backward()
        opt.step()
    step()
    t = time.perf_counter()
    for _ in range(steps):
        step()
    return steps * len(x) / (time.perf_counter() - t)


def main():
    m = machine_info()
    print(m["cpu"], m["cpu_flags"], torch.get_num_threads())
    x = torch.randint(0, 2, (33, 4, 224, 224), dtype=torch.uint8).contiguous(memory_format=torch.channels_last)
    for ch in WIDTHS:
        net = get_model("gridnet", input_shape=(4, 224, 224), channels=ch)
        inf = prepare_for_inference(net)
        with FlopCounterMode(display=False) as fc, torch.inference_mode():
            inf(x[:1])
        with torch.inference_mode():
            per_pass = 1e3 / rate(lambda inf=inf: inf(x), len(x), repeats=5)
        tr = train_rate(net, x[:32].float().contiguous(memory_format=torch.channels_last))
        print(ch, f"{fc.get_total_flops() / 2e9:.3f} GMAC, pass {per_pass:.3f} ms (batch 33), "
                  f"train fwd+bwd {tr:.0f} pairs/s (no raster)")


if __name__ == "__main__":
    main()
