"""What a pass costs with a narrower trunk: gridnet on the shipped input (4 x 224 x 224: 15 m and 45 m grids of both
scans) at several conv widths, untrained, BatchNorm folded, fp32: multiply-adds, ms per pass at batch 33, and
forward + backward pairs/s at batch 32 (no rasterizing). python results/cost/prototypes/widths.py
"""
import time, torch
from gridodom.models import get_model, prepare_for_inference
from gridodom.report import machine_info
m = machine_info(); print(m['cpu'], m['cpu_flags'], torch.get_num_threads())
from torch.utils.flop_counter import FlopCounterMode
for ch in [(16,32,64,128,256),(12,24,48,96,192),(8,16,32,64,128),(8,16,32,64,256),(8,24,48,96,128)]:
    net = get_model("gridnet", input_shape=(4,224,224), channels=ch)
    inf = prepare_for_inference(net)
    x = torch.randint(0,2,(33,4,224,224),dtype=torch.uint8).contiguous(memory_format=torch.channels_last)
    with FlopCounterMode(display=False) as fc:
        with torch.inference_mode(): inf(x[:1])
    with torch.inference_mode():
        inf(x); best=1e9
        for _ in range(5):
            t=time.perf_counter(); inf(x); inf(x); best=min(best,(time.perf_counter()-t)/66)
    # training step rate
    net.train(); net=net.to(memory_format=torch.channels_last); opt=torch.optim.AdamW(net.parameters())
    xb=x[:32].float().contiguous(memory_format=torch.channels_last)
    def step():
        opt.zero_grad(); net(xb)[:, :3].abs().mean().backward(); opt.step()
    step(); t=time.perf_counter()
    for _ in range(4): step()
    tr=128/(time.perf_counter()-t)
    print(ch, f"{fc.get_total_flops()/1e9/2:.3f} GMAC, pass {1e3*best:.3f} ms (batch 33), train fwd+bwd {tr:.0f} pairs/s (no raster)")
