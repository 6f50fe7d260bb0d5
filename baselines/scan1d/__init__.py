"""The second paper's 1D panoramic-scan network as a baseline (plugin: ``model.plugin: baselines.scan1d``).

Importing this package registers, in gridodom's registries:

- the encoder ``bins1d`` (``encoder.Bins1DEncoder``): each scan of a pair
  binned into N = 360 / beta angle bins, minimum range per bin, 0 for an
  empty bin (``baselines.binning``), stacked as (M, 2, N) float32;
- the models ``scan1d`` (96,547 parameters at N = 360 with the paper's three
  outputs) and ``scan1d-large`` (1,411,619), see ``model``.

Train, evaluate, stream and export it with the project's pipeline::

    python -m gridodom.train --config configs/scan1d.yaml
    python -m gridodom.evaluate --checkpoint runs/scan1d --data data/sim-default --precision fp32 --threads 1
    python -m gridodom.export --checkpoint runs/scan1d --onnx scan1d.onnx --check
    python -m baselines.scan1d bench --checkpoint runs/scan1d   # batched inference pairs/s

(fp32 and one thread: bf16 is slower for these small convolutions, and two
threads stall on a busy 2-core CPU.) The paper's target scaling
(``--set 'model.args={target_scaling: paper}'``) needs a trainer that honours
``Scan1DNet.fixed_target_scaling``; until gridodom.train does,
``python -m baselines.scan1d train ...`` (same arguments as gridodom.train)
runs the same trainer with it (``train_with_scaling``).
"""

from __future__ import annotations

import contextlib

from baselines.scan1d.encoder import Bins1DEncoder
from baselines.scan1d.model import (
    PAPER_TARGET_STD,
    Scan1DNet,
    fixed_target_scaling,
    scan1d,
    scan1d_large,
)

__all__ = ["Bins1DEncoder", "Scan1DNet", "scan1d", "scan1d_large", "fixed_target_scaling",
           "PAPER_TARGET_STD", "paper_scaling_for", "train_with_scaling"]


def paper_scaling_for(cfg) -> tuple | None:
    """(mean, std) a ``gridodom.train.TrainRoot`` asks for via ``model.args.target_scaling``, else None."""
    import numpy as np

    from baselines.scan1d.model import TARGET_SCALINGS
    from gridodom.errors import ConfigError

    s = (cfg.model.args or {}).get("target_scaling", "standard")
    if s not in TARGET_SCALINGS:
        raise ConfigError(f"model.args.target_scaling must be one of {list(TARGET_SCALINGS)}, got {s!r}")
    if s == "paper":
        return np.zeros(3), np.asarray(PAPER_TARGET_STD, np.float64)
    return None


@contextlib.contextmanager
def _fixed_label_stats(mean, std):
    """Make ``PairSet.label_stats`` return (mean, std) while the block runs (trainer workaround)."""
    import numpy as np

    from gridodom.pairs import PairSet

    original = PairSet.label_stats

    def fixed(self, *args, **kwargs):
        return np.array(mean, np.float64), np.array(std, np.float64)

    PairSet.label_stats = fixed
    try:
        yield
    finally:
        PairSet.label_stats = original


def train_with_scaling(cfg, **kwargs):
    """``gridodom.train.train(cfg)`` with the target scaling that ``cfg.model.args`` selects.

    "standard": the trainer as it is; "paper": targets scaled to metres and
    degrees / 100 (mean 0, std ``PAPER_TARGET_STD``), stored in the
    checkpoint's ``scaling`` so that evaluation, streaming and export use it.
    """
    from gridodom.train import train

    fixed = paper_scaling_for(cfg)
    if fixed is None:
        return train(cfg, **kwargs)
    with _fixed_label_stats(*fixed):
        return train(cfg, **kwargs)
