"""One pass of the shipped network, eager against torch.compile (default mode), batches of 64, interleaved.
python results/cost/compile_ab.py"""
import time

import torch

from gridodom.odometer import NetworkEstimator

torch.set_num_threads(2)
est = NetworkEstimator.from_checkpoint("pretrained", precision="auto")
net = est.net.eval()
print("dtype", est.dtype, "input", est.encoder.input_shape)
x = torch.zeros((64, *est.encoder.input_shape), dtype=est.dtype).contiguous(memory_format=torch.channels_last)
x.random_(0, 2)
def timeit(f, n=10):
    with torch.inference_mode():
        f(x)
        f(x)
        t = time.perf_counter()
        for _ in range(n):
            f(x)
        return (time.perf_counter() - t) / n / 64 * 1e3
t0 = time.perf_counter()
comp = torch.compile(net)
with torch.inference_mode():
    comp(x)
print(f"compile {time.perf_counter() - t0:.1f} s")
for _ in range(3):
    print(f"eager {timeit(net):.3f} ms/pair, compiled {timeit(comp):.3f} ms/pair", flush=True)
