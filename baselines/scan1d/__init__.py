"""The second paper's 1D panoramic-scan network as a baseline (plugin: ``model.plugin: baselines.scan1d``).

Importing this package registers, in gridodom's registries:

- the encoder ``bins1d`` (``encoder.Bins1DEncoder``): each scan of a pair
  binned into N = 360 / beta angle bins, minimum range per bin, 0 for an
  empty bin (``gridodom.binning``), stacked as (M, 2, N) float32;
- the models ``scan1d`` (96,547 parameters at N = 360 with the paper's three
  outputs) and ``scan1d-large`` (1,411,619), see ``model``.

Train, evaluate, stream and export it with the project's pipeline::

    python -m gridodom.train --config configs/scan1d.yaml
    python -m gridodom.evaluate --checkpoint runs/scan1d --data data/sim-default --precision fp32 --threads 1
    python -m gridodom.export --checkpoint runs/scan1d --onnx scan1d.onnx --check
    python -m baselines.scan1d bench --checkpoint runs/scan1d   # batched inference pairs/s

(fp32 and one thread: bf16 is slower for these small convolutions, and two
threads stall on a busy 2-core CPU.) The paper's target scaling (metres and
degrees / 100): ``--set 'model.args={target_scaling: paper}'``; the trainer
reads it from the model (``gridodom.train.target_scaling``) and stores it in
the checkpoint.
"""

from __future__ import annotations

from baselines.scan1d.encoder import Bins1DEncoder
from baselines.scan1d.model import (
    PAPER_TARGET_STD,
    Scan1DNet,
    fixed_target_scaling,
    scan1d,
    scan1d_large,
)

__all__ = ["Bins1DEncoder", "Scan1DNet", "scan1d", "scan1d_large", "fixed_target_scaling",
           "PAPER_TARGET_STD"]
