"""Evaluate a trained network: ``python -m gridodom.evaluate --checkpoint C --data DIR [--out DIR]``.

Runs the checkpoint's network (``NetworkEstimator``) over consecutive (every
``--skip``-th) scan pairs of the chosen sequences and writes the files every
evaluation writes (DESIGN.md): ``metrics.json``, ``metrics.md``,
``trajectories/<seq>.tum`` / ``.ref.tum`` / ``.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from gridodom.checkpoint import load_checkpoint, resolve_checkpoint
from gridodom.cli import add_eval_args, load_sequences, run_main
from gridodom.errors import ConfigError
from gridodom.interrupt import graceful_stop
from gridodom.threads import set_cpu_threads
from gridodom.train import evaluate_checkpoint

__all__ = ["main"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gridodom.evaluate", description=__doc__.split("\n")[0])
    p.add_argument("--checkpoint", required=True, help="checkpoint file or run folder (its best.pt)")
    add_eval_args(p)
    p.add_argument("--device", default="cpu", help="cpu | cuda | cuda:N")
    p.add_argument("--precision", default="auto", choices=["fp32", "bf16", "auto"],
                   help="network arithmetic (auto: bf16 where the device has fast bf16)")
    p.add_argument("--batch-size", type=int, default=256, help="pairs per network call")
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (0 = all cores)")
    args = p.parse_args(argv)
    if args.device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError("--device cuda but no CUDA device is available")
    if args.threads:
        set_cpu_threads(args.threads)
    ckpt_path = resolve_checkpoint(args.checkpoint)
    name = load_checkpoint(ckpt_path)["model"]["name"]
    out = args.out or Path("runs") / "eval" / name
    seqs = load_sequences(args.data, args.split, args.sequence)
    if not seqs:
        raise ConfigError(f"no sequences to evaluate in {args.data} (split {args.split})")
    with graceful_stop("raise"):  # SIGTERM as Ctrl-C: the finished sequences are written, then exit 143
        evaluate_checkpoint(ckpt_path, seqs, out, args.precision, args.device, args.skip, args.max_steps,
                            plots=not args.no_plots, progress=not args.no_progress, batch_size=args.batch_size)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
