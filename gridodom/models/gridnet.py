"""``gridnet``: the occupancy-grid pose network (the default model).

The conv trunk of the first paper (scan-matching-cnn): five 5 x 5 / stride 2
/ unpadded convolutions with 16, 32, 64, 128 and 256 channels, BatchNorm +
ReLU after each (224 -> 110 -> 53 -> 25 -> 11 -> 4, so 256 * 4 * 4 = 4096
features), then ONE fully connected head with all three outputs (dx, dy,
dtheta) instead of the paper's three separate networks, plus six outputs for
a full 3 x 3 covariance (Cholesky factor, see ``gridodom.models``).

The paper's 16-unit bottleneck layer dies easily under ReLU, so the head is
4096 -> 256 -> 3 by default (``head_hidden``). The covariance outputs come
from a small separate head (256 -> 64 -> 6) that reads the pose features
*detached* (``uncertainty_detach``): trained with a Gaussian NLL it learns
how wrong the pose is without pulling the shared features away from the
pose itself. Measured here, letting the NLL gradient into the trunk slowed
learning (train L1 0.37 vs 0.20 in standardised units after 400 steps).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torchvision.ops import Conv2dNormActivation

from gridodom.models import UNCERTAINTY_DIMS, register

__all__ = ["GridNet", "conv_trunk", "pose_outputs", "trunk_output_size", "gridnet"]


def trunk_output_size(size: int, layers: int, kernel_size: int = 5, stride: int = 2) -> int:
    """Spatial size after ``layers`` unpadded convolutions (224 -> 4 for the paper's trunk)."""
    for _ in range(layers):
        size = (size - kernel_size) // stride + 1
    return size


def conv_trunk(in_channels: int, channels: Sequence[int], kernel_size: int = 5,
               stride: int = 2) -> nn.Sequential:
    """Conv (no padding) + BatchNorm + ReLU blocks, one per entry of ``channels``."""
    blocks, c = [], in_channels
    for c_out in channels:
        blocks.append(Conv2dNormActivation(c, c_out, kernel_size, stride, padding=0,
                                           norm_layer=nn.BatchNorm2d, activation_layer=nn.ReLU))
        c = c_out
    return nn.Sequential(*blocks)


def pose_outputs(width: int, uncertainty: str, uncertainty_hidden: int) -> tuple[nn.Linear, nn.Sequential | None]:
    """The pose output (``width`` -> 3) and the covariance head (``width`` -> ``uncertainty_hidden`` -> 6, None
    without one), initialised to start near the mean motion and unit variance."""
    out, unc = nn.Linear(width, 3), None
    if UNCERTAINTY_DIMS[uncertainty]:
        unc = nn.Sequential(nn.Linear(width, uncertainty_hidden), nn.ReLU(inplace=True),
                            nn.Linear(uncertainty_hidden, UNCERTAINTY_DIMS[uncertainty]))
        nn.init.zeros_(unc[-1].bias)
    nn.init.zeros_(out.bias)
    with torch.no_grad():
        out.weight.mul_(0.1)  # start near the mean motion
        if unc is not None:
            unc[-1].weight.mul_(0.1)  # ... and unit variance
    return out, unc


class GridNet(nn.Module):
    """Two stacked occupancy grids (B, 2, S, S) -> (B, 3 + U) standardised pose and uncertainty."""

    def __init__(self, input_shape: Sequence[int] = (2, 224, 224),
                 channels: Sequence[int] = (16, 32, 64, 128, 256), kernel_size: int = 5,
                 stride: int = 2, head_hidden: Sequence[int] = (256,), dropout: float = 0.0,
                 uncertainty: str = "cholesky", uncertainty_hidden: int = 64,
                 uncertainty_detach: bool = True):
        super().__init__()
        if len(input_shape) != 3 or input_shape[1] != input_shape[2]:
            raise ValueError(f"gridnet: input_shape must be (C, S, S), got {tuple(input_shape)}")
        if uncertainty not in UNCERTAINTY_DIMS:
            raise ValueError(f"gridnet: uncertainty must be one of {list(UNCERTAINTY_DIMS)}, got {uncertainty!r}")
        c_in, size = int(input_shape[0]), int(input_shape[1])
        out = trunk_output_size(size, len(channels), kernel_size, stride)
        if out < 1:
            raise ValueError(f"gridnet: a {size}-cell grid is too small for {len(channels)} conv layers")
        self.uncertainty = uncertainty
        self.trunk = conv_trunk(c_in, channels, kernel_size, stride)
        features = channels[-1] * out * out  # 4096 for the paper's trunk
        layers: list[nn.Module] = [nn.Flatten()]
        width = features
        for h in head_hidden:
            layers += [nn.Linear(width, h), nn.ReLU(inplace=True)]
            if dropout:
                layers.append(nn.Dropout(dropout))
            width = h
        self.head = nn.Sequential(*layers)
        self.out, self.unc = pose_outputs(width, uncertainty, uncertainty_hidden)
        self.detach = bool(uncertainty_detach)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.to(self.out.weight.dtype)  # uint8 grids -> float       (B, 2, S, S)
        h = self.head(self.trunk(x))  # (B, 256)
        mean = self.out(h)  # (B, 3)
        if self.unc is None:
            return mean
        return torch.cat([mean, self.unc(h.detach() if self.detach else h)], dim=1)  # (B, 3 + 6)


@register("gridnet", encoder="grid", description="paper conv trunk, one 3-output head + Cholesky covariance")
def gridnet(*, input_shape=(2, 224, 224), channels=(16, 32, 64, 128, 256), kernel_size=5, stride=2,
            head_hidden=(256,), dropout=0.0, uncertainty="cholesky", uncertainty_hidden=64,
            uncertainty_detach=True) -> GridNet:
    """The default grid network. ``channels``: conv widths; ``head_hidden``: FC widths;
    ``uncertainty``: "cholesky" (full covariance) or "none"; ``uncertainty_hidden``: width of the
    covariance head; ``uncertainty_detach``: keep the NLL gradient out of the shared features."""
    return GridNet(tuple(input_shape), tuple(channels), kernel_size, stride, tuple(head_hidden),
                   dropout, uncertainty, uncertainty_hidden, uncertainty_detach)
