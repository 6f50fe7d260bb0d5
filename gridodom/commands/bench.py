"""Speed benchmark: ``python -m gridodom.bench [--checkpoint C | --model NAME] [--pairs N]``.

Measures, on this machine with the stated thread count:

1. rasterization: scans/s for 360-beam scans of a 10 m x 8 m rectangular room
   (``raster.rasterize``, numba, parallel over scans);
2. batched inference including rasterization: pairs/s of
   ``NetworkEstimator.estimate_pairs`` in fp32 and bf16;
3. training: pairs/s of forward + backward + AdamW steps including
   rasterization and augmentation, fp32 and bf16 autocast;
4. with ``--busy-neighbour``: the real training loop (default config and
   data) with one busy single-threaded process started part-way through,
   against the idle 1-thread step (``gridodom.threads``).

A fresh model with random weights times the same as a trained one, so no
checkpoint is needed. Not a test: timings depend on the load of the machine.
"""

from __future__ import annotations

import argparse
import logging
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

import baselines.scan1d  # noqa: F401  (registers the scan1d models and the bins1d encoder)
from data_tools.readers import read_input
from data_tools.sim import SimConfig, plan_split, resolve, simulate_sequence
from gridodom.checkpoint import load_checkpoint
from gridodom.cli import run_main
from gridodom.commands.odometry import build_method
from gridodom.commands.train import ensure_default_data, resolve_config, train
from gridodom.config import load_config
from gridodom.encoders import Encoder, GridEncoder
from gridodom.evaluation import run_sequence
from gridodom.grid import GridSpec
from gridodom.io import atomic_write_json
from gridodom.models import count_parameters, get_model, model_entry, split_output
from gridodom.odometer import NetworkEstimator, Odometer, bf16_supported, model_from_checkpoint
from gridodom.presets import network_preset
from gridodom.report import machine_info
from gridodom.scan import Scan
from gridodom.speed import bench_inference, bench_raster, count_passes, room_scans
from gridodom.threads import set_cpu_threads

__all__ = ["bench_training", "bench_busy_neighbour", "main"]

logger = logging.getLogger(__name__)


def bench_training(model, encoder: Encoder, steps: int = 6, batch_size: int = 64, amp: bool = True) -> float:
    """Training pairs per second (rasterize + forward + backward + AdamW step)."""
    model = model.train()
    if len(encoder.input_shape) == 3:
        model = model.to(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    r, a = room_scans(batch_size + 1)
    buf = np.empty((batch_size, *encoder.input_shape), encoder.input_dtype)
    y = torch.zeros(batch_size, 3)

    def one():
        x = torch.from_numpy(encoder.encode(r[:-1], a[:-1], r[1:], a[1:], out=buf))
        if x.ndim == 4:
            x = x.contiguous(memory_format=torch.channels_last)
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=amp):
            out = model(x)
        loss = (split_output(out.float(), model.uncertainty)[0] - y).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()

    one()
    t = time.perf_counter()
    for _ in range(steps):
        one()
    return steps * batch_size / (time.perf_counter() - t)


def bench_busy_neighbour(idle_steps: int = 40, busy_steps: int = 120, reference_steps: int = 60,
                         data_root: str = "data/sim-default") -> dict:
    """Training step times (s) of the default config: idle at 1 thread, then with auto threads while one
    busy single-threaded process runs from step ``idle_steps`` on."""
    ensure_default_data(data_root)
    out = tempfile.mkdtemp(prefix="gridodom-bench-")
    base = ["train.progress=false", "train.eval_test=false", f"train.out_dir={out}", f"data.root={data_root}"]

    def steps(overrides, n, at=None):
        times, hog = [], {}

        def on_step(step, seconds):
            times.append(seconds)
            if at is not None and step == at and "p" not in hog:
                hog["p"] = subprocess.Popen([sys.executable, "-c", "while True: pass"])

        try:
            train(resolve_config(None, [*base, *overrides]), stop_after_step=n, on_step=on_step)
        finally:
            if "p" in hog:
                hog["p"].kill()
        return np.array(times)

    logger.info(f"idle, 1 thread: {reference_steps} steps")
    ref = steps(["train.threads=1"], reference_steps)
    logger.info(f"auto threads: {idle_steps} idle steps, then {busy_steps} with a busy neighbour")
    run = steps(["train.threads=0"], idle_steps + busy_steps, at=idle_steps)
    busy = run[idle_steps:]
    return {"idle_1thread_step_s": float(np.median(ref[5:])), "idle_auto_step_s": float(np.median(run[5:idle_steps])),
            "busy_auto_step_mean_s": float(busy.mean()), "busy_auto_step_median_s": float(np.median(busy)),
            "busy_over_idle_1thread": float(busy.mean() / np.median(ref[5:]))}


def _busy(n: int):
    """``n`` busy single-threaded processes (a neighbour on the machine); kill them when done."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def bench_busy_inference(log, scans: int = 400, warmup: int = 20, neighbours: int = 1,
                         thread_choices=(0, 1, 2)) -> dict:
    """Per-scan times (s) of the streaming ``Odometer.from_pretrained(threads=T)`` over the first ``scans`` scans
    of ``log``, idle and with ``neighbours`` busy processes beside it, for each thread choice (0: the tuner).
    Each run starts with ``warmup`` scans that are not timed; the figures are the median and the 90th
    percentile of the rest."""
    (seq,) = read_input(log)[:1]
    seq_scans = [Scan(seq.ranges[k], seq.angles[k], max_range_m=seq.sensor.max_range_m,
                      timestamp=float(seq.timestamps[k])) for k in range(min(len(seq), scans + warmup))]

    def run(threads: int) -> np.ndarray:
        odo = Odometer.from_pretrained(threads=threads)
        times = []
        for k, scan in enumerate(seq_scans):
            t0 = time.perf_counter()
            odo.step(scan)
            if k >= warmup:
                times.append(time.perf_counter() - t0)
        return np.array(times)

    out = {}
    for load in ("idle", "busy"):
        hogs = _busy(neighbours) if load == "busy" else []
        try:
            for threads in thread_choices:
                logger.info(f"{load}, threads {threads or 'auto'}: {len(seq_scans) - warmup} scans of {seq.name}")
                t = run(threads)
                key = f"{load}_threads_{threads or 'auto'}"
                out[f"{key}_median_ms"] = 1000 * float(np.median(t))
                out[f"{key}_p90_ms"] = 1000 * float(np.percentile(t, 90))
        finally:
            for h in hogs:
                h.kill()
    for threads in thread_choices:
        key = f"threads_{threads or 'auto'}"
        for stat in ("median", "p90"):
            out[f"busy_over_idle_{key}_{stat}"] = out[f"busy_{key}_{stat}_ms"] / out[f"idle_{key}_{stat}_ms"]
    return out


FLOP_PER_CYCLE_FP32 = {"avx512f": 64, "avx2": 32}  # per core: two FMA ports x vector lanes x 2 (multiply-add)


BF16_FLOP_PER_CYCLE_AMX = 2048  # per core: AMX's tile multiply, 1024 bf16 multiply-adds a cycle


def peak_gflops(machine: dict, threads: int, precision: str = "fp32") -> float:
    """The CPU's peak in GFLOP/s over ``threads`` cores at ``precision`` (fp32 or bf16): the nominal frequency
    (the model name's, else /proc/cpuinfo's current one) times the FMA width its flags allow; bf16 doubles the
    lanes where the CPU multiplies bf16 pairs (AVX512-BF16), AMX's tiles take ``BF16_FLOP_PER_CYCLE_AMX``, and
    elsewhere bf16 runs at the fp32 rate (oneDNN converts)."""
    flags = set(machine.get("cpu_flags", ()))
    per_cycle = next((v for k, v in FLOP_PER_CYCLE_FP32.items() if k in flags and "fma" in flags), 8)
    if precision == "bf16":
        per_cycle = BF16_FLOP_PER_CYCLE_AMX if "amx_bf16" in flags else per_cycle * (2 if "avx512_bf16" in flags else 1)
    ghz = float("nan")
    try:
        with open("/proc/cpuinfo") as f:
            mhz = [float(line.split(":")[1]) for line in f if line.startswith("cpu MHz")]
        ghz = max(mhz) / 1000 if mhz else ghz
    except OSError:
        pass
    return per_cycle * ghz * threads


def _warp_flops(est: NetworkEstimator) -> tuple[int, int]:
    """FLOPs of a warping model's encoding of one scan and of one pass (a head on warped maps)."""
    k, size = est.encoder.input_shape[0] // 2, est.encoder.input_shape[1]  # a pair's grids are two a scale
    grids = torch.zeros((1, k, size, size), dtype=est.dtype).contiguous(memory_format=torch.channels_last)
    with torch.inference_mode():
        with FlopCounterMode(display=False) as enc:
            a, b = est.net.project(est.net.encode(grids))
        with FlopCounterMode(display=False) as head:
            est.net.head(a, b, torch.zeros(1, 3))
    return enc.get_total_flops(), head.get_total_flops()


def bench_regimes(checkpoint: str = "pretrained", keyframe_log: str = "samples/aces-corrected.log.gz",
                  stream_scans: int = 300, keyframe_scans: int = 120, hybrid_checkpoint: str | None = None) -> dict:
    """The shipped network per regime: network passes per pair and ms per pair over consecutive pairs, on a
    simulated 10 Hz stream (the checkpoint's own setting) and on a keyframe log (the ``keyframe-search``
    preset); single-pass pairs/s; FLOPs of one pass and the achieved GFLOP/s against the CPU's peak. And the hybrids
    that ``gridodom odometry --method hybrid`` runs with ``hybrid_checkpoint`` (None: its default, the shipped network;
    on the keyframe log behind the coarse one's screen), their matchers' share of the time included, beside the
    matcher each stands in for: csm on the stream, the wide matcher on the keyframe log."""
    res = resolve(load_config(SimConfig, "configs/sim.yaml"))
    stream = simulate_sequence(res, plan_split(res, "test")[0]).sequence
    (keyframes,) = read_input(keyframe_log)[:1]
    data = {"stream": (stream, {}), "keyframe": (keyframes, network_preset("keyframe-search"))}
    scans = {"stream": stream_scans, "keyframe": keyframe_scans}
    out = {}
    for regime, (seq, search) in data.items():
        est = NetworkEstimator.from_checkpoint(checkpoint, precision="auto", **search)
        seen = count_passes(est)
        run_sequence(est, seq, max_steps=8, progress=False)  # warm-up
        seen["rows"] = seen["proposer_rows"] = 0
        r = run_sequence(est, seq, max_steps=scans[regime], progress=False)
        out[f"{regime}_passes_per_pair"] = seen["rows"] / r.steps
        if est.proposer_network() is not None:  # a cheaper network's passes first (its own count)
            out[f"{regime}_proposer_passes_per_pair"] = seen["proposer_rows"] / r.steps
        out[f"{regime}_ms_per_pair"] = 1000 * r.seconds / r.steps
        out[f"{regime}_pairs"] = r.steps
    for name, est, regime in (("stream_hybrid", build_method("hybrid", hybrid_checkpoint), "stream"),
                              ("stream_csm", build_method("csm"), "stream"),
                              ("keyframe_hybrid", build_method("hybrid", hybrid_checkpoint, sparse=True), "keyframe"),
                              ("keyframe_csm_wide", build_method("csm-wide"), "keyframe")):
        seq = data[regime][0]
        net = getattr(est, "network", None)
        seen = count_passes(net) if net is not None else {"rows": 0, "proposer_rows": 0}
        run_sequence(est, seq, max_steps=8, progress=False)  # warm-up (numba's kernels, the network)
        seen["rows"] = seen["proposer_rows"] = 0
        r = run_sequence(est, seq, max_steps=scans[regime], progress=False)
        if net is not None:
            out[f"{name}_passes_per_pair"] = seen["rows"] / r.steps
            if net.proposer_network() is not None and net.proposer_passes:
                out[f"{name}_proposer_passes_per_pair"] = seen["proposer_rows"] / r.steps
        out[f"{name}_ms_per_pair"] = 1000 * r.seconds / r.steps
    single = NetworkEstimator.from_checkpoint(checkpoint, precision="auto", passes=1, keyframe_m=0.0,
                                              proposer_passes=0, proposer_keyframe_passes=0)
    seen = count_passes(single)
    run_sequence(single, stream, max_steps=8, progress=False)
    seen["rows"] = 0
    r = run_sequence(single, stream, max_steps=stream_scans, progress=False)
    out["single_pass_pairs_per_s"] = r.steps / r.seconds
    passes = seen["rows"] / r.steps
    if single.warps:  # a pass is a head on warped maps; each scan of the stream is encoded once
        out["gflop_per_scan"], out["gflop_per_pass"] = (v / 1e9 for v in _warp_flops(single))
        per_pair = out["gflop_per_scan"] + out["gflop_per_pass"] * passes
    else:
        with FlopCounterMode(display=False) as flops:
            x = torch.zeros((1, *single.encoder.input_shape), dtype=single.dtype)
            with torch.inference_mode():
                single.net(x.contiguous(memory_format=torch.channels_last) if x.ndim == 4 else x)
        out["gflop_per_pass"] = flops.get_total_flops() / 1e9
        per_pair = out["gflop_per_pass"] * passes
    out["achieved_gflops"] = per_pair * out["single_pass_pairs_per_s"]
    out["peak_gflops"] = peak_gflops(machine_info("cpu"), torch.get_num_threads(), single.precision)  # its own
    out["share_of_peak"] = out["achieved_gflops"] / out["peak_gflops"]
    out["precision"] = single.precision
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="gridodom bench", description=__doc__.split("\n")[0])
    p.add_argument("--checkpoint", default=None, help="time this checkpoint's model (default: a fresh --model)")
    p.add_argument("--model", default="gridnet", help="registered model to time when no checkpoint is given")
    p.add_argument("--pairs", type=int, default=1024, help="pairs per inference measurement")
    p.add_argument("--train-steps", type=int, default=6, help="training steps to time (0 = skip)")
    p.add_argument("--threads", type=int, default=0, help="torch threads (0 = all cores)")
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    p.add_argument("--busy-neighbour", action="store_true",
                   help="only time training steps with a busy process on another core (default config and data); "
                        "with --log, the streaming Odometer on that log's scans instead")
    p.add_argument("--log", default=None, help="--busy-neighbour: time the shipped network's streaming Odometer "
                                               "on this log (CARMEN log, bag or data set), idle and busy")
    p.add_argument("--scans", type=int, default=400, help="--busy-neighbour --log: scans to time per run")
    p.add_argument("--regimes", action="store_true",
                   help="the shipped network (or --checkpoint) per regime: passes and ms per pair on a simulated "
                        "10 Hz stream and on a keyframe log (--keyframe-log), single-pass pairs/s, GFLOP/s "
                        "against the CPU's peak; and the hybrids (their default networks or --checkpoint) beside "
                        "the matchers they stand in for: csm on the stream, the wide matcher on the keyframe log")
    p.add_argument("--keyframe-log", default="samples/aces-corrected.log.gz", help="--regimes: the keyframe log")
    args = p.parse_args(argv)
    if args.regimes:
        if args.threads:
            set_cpu_threads(args.threads)
        res = {"machine": machine_info("cpu"),
               **bench_regimes(args.checkpoint or "pretrained", args.keyframe_log, hybrid_checkpoint=args.checkpoint)}
        m = res["machine"]
        print(f"{args.checkpoint or 'pretrained'} on {m['cpu']} ({', '.join(m['cpu_flags']) or 'no vector flags'}), "
              f"{torch.get_num_threads()} threads, {res['precision']}")
        for k, v in res.items():
            if k not in ("machine", "precision"):
                print(f"  {k:32s} {v:10.4g}")
        if args.json:
            atomic_write_json(args.json, res)
        return 0
    if args.busy_neighbour:
        figures = bench_busy_inference(args.log, args.scans) if args.log else bench_busy_neighbour()
        res = {"machine": machine_info("cpu"), **figures}
        for k, v in res.items():
            if k != "machine":
                print(f"  {k:28s} {v:8.3f}")
        if args.json:
            atomic_write_json(args.json, res)
        return 0
    if args.threads:
        set_cpu_threads(args.threads)
    if args.checkpoint:
        model, encoder = model_from_checkpoint(load_checkpoint(args.checkpoint))
        name = load_checkpoint(args.checkpoint)["model"]["name"]
    else:
        if model_entry(args.model).encoder != "grid":
            raise SystemExit("without --checkpoint only grid models can be timed")
        encoder = GridEncoder()
        model, name = get_model(args.model, input_shape=encoder.input_shape), args.model
    spec = encoder.spec if isinstance(encoder, GridEncoder) else GridSpec()
    res = {"machine": machine_info("cpu"), "model": name, "parameters": count_parameters(model),
           "raster_scans_per_s": bench_raster(spec)}
    precisions = ["fp32", "bf16"] if bf16_supported() else ["fp32"]
    for prec in precisions:
        res[f"inference_pairs_per_s_{prec}"] = bench_inference(model, encoder, args.pairs, prec)
    if args.train_steps:
        for amp in ([False, True] if bf16_supported() else [False]):
            key = "train_pairs_per_s_" + ("bf16" if amp else "fp32")
            res[key] = bench_training(model, encoder, args.train_steps, amp=amp)
    m = res["machine"]
    print(f"{name} ({res['parameters']:,} parameters) on {m['cpu']}, {m['threads']} threads")
    for k, v in res.items():
        if k.endswith("_per_s") or "_per_s_" in k:
            print(f"  {k:32s} {v:10.0f}")
    if args.json:
        atomic_write_json(args.json, res)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
