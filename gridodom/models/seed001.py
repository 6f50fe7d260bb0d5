"""``seed001``: the first paper's network as published, to reproduce its row.

scan-matching-cnn trained three separate one-output networks, for x, y and
theta, each: five 5 x 5 / stride 2 / unpadded convolutions with 16, 32, 64,
128 and 256 channels, BatchNorm + ReLU between, then fully connected
4096 -> 256 -> 16 -> 1 with ReLU, L1 loss, Adam 1e-4, batch 1. Here the three
networks are three towers of one module so that they train, evaluate and
export together; it predicts no uncertainty (the evaluator fits a constant
covariance on the validation split).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from gridodom.models import register
from gridodom.models.gridnet import conv_trunk, trunk_output_size

__all__ = ["SeedTower", "Seed001", "seed001"]


class SeedTower(nn.Module):
    """One of the paper's networks: grids (B, 2, S, S) -> one output (B, 1)."""

    def __init__(self, input_shape: Sequence[int], channels: Sequence[int], fc: Sequence[int]):
        super().__init__()
        c_in, size = int(input_shape[0]), int(input_shape[1])
        out = trunk_output_size(size, len(channels))
        if out < 1:
            raise ValueError(f"seed001: a {size}-cell grid is too small for {len(channels)} conv layers")
        self.trunk = conv_trunk(c_in, channels)
        layers: list[nn.Module] = [nn.Flatten()]
        width = channels[-1] * out * out  # 4096
        for h in fc:
            layers += [nn.Linear(width, h), nn.ReLU(inplace=True)]
            width = h
        layers.append(nn.Linear(width, 1))
        self.head = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(x))


class Seed001(nn.Module):
    """Three towers for dx, dy and dtheta: (B, 2, S, S) -> (B, 3)."""

    uncertainty = "none"

    def __init__(self, input_shape: Sequence[int] = (2, 224, 224),
                 channels: Sequence[int] = (16, 32, 64, 128, 256), fc: Sequence[int] = (256, 16)):
        super().__init__()
        if len(input_shape) != 3 or input_shape[1] != input_shape[2]:
            raise ValueError(f"seed001: input_shape must be (C, S, S), got {tuple(input_shape)}")
        self.towers = nn.ModuleList([SeedTower(input_shape, channels, fc) for _ in range(3)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.to(self.towers[0].head[-1].weight.dtype)  # (B, 2, S, S)
        return torch.cat([t(x) for t in self.towers], dim=1)  # (B, 3)


@register("seed001", encoder="grid", description="the first paper's three one-output networks")
def seed001(*, input_shape=(2, 224, 224), channels=(16, 32, 64, 128, 256), fc=(256, 16)) -> Seed001:
    """The published layer table: ``channels`` conv widths, ``fc`` hidden FC widths (4096 -> 256 -> 16 -> 1)."""
    return Seed001(tuple(input_shape), tuple(channels), tuple(fc))
