"""``gridwarp``: the grid network with each scan encoded once, a pass a warp of its feature maps and a small head.

The stacked-pair ``gridnet`` re-draws scan 2 through the estimate so far and
runs the whole trunk again for every pass of a search. Here each scan's
grids (the 15 m grid and, with the grid-context input, the 45 m one) go
through a trunk of their own once (``encode``: the first ``warp_after``
convolutions of ``channels``); a pass moves scan 2's feature maps by the
estimate so far (``warp``: bilinear sampling at the metric position of each
feature cell, each scale with its own metres per cell), stacks them with
scan 1's, and runs a 1 x 1 fusion, the rest of the convolutions and the
fully connected head (``head``): a small part of the multiply-adds of a
pass of the stacked network of the same width.

``forward(x, start)`` takes a stacked pair as ``gridnet`` does (the
encoder's layout: scan 1's and scan 2's grid of each scale in turn) and
the estimate so far ``start`` (B, 3) (dx m, dy m, dtheta rad; None: zero
motion) and answers the residual ``R`` with ``T = R * start``, standardised
as the trainer's targets, plus the covariance parameters of ``R``. The
trainer draws the starts (``draw_starts``), so the head learns from warped
features what the search will show it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from gridodom import se2
from gridodom.models import UNCERTAINTY_DIMS, register
from gridodom.models.gridnet import conv_trunk, pose_outputs, trunk_output_size

__all__ = ["GridWarp", "feature_centres_cells", "draw_starts", "move_grids", "gridwarp"]


def feature_centres_cells(size: int, layers: int, kernel_size: int = 5, stride: int = 2) -> np.ndarray:
    """Input-grid coordinates (cells; 0.5 = the centre of cell 0) of the centres of the feature cells after
    ``layers`` unpadded convolutions, along one axis: (N,)."""
    first, step, n = 0.5, 1.0, size
    for _ in range(layers):
        first += step * (kernel_size - 1) / 2
        step *= stride
        n = (n - kernel_size) // stride + 1
    return first + step * np.arange(n)


def draw_starts(poses: np.ndarray, rng: np.random.Generator, zero_share: float = 0.35,
                near_share: float = 0.35, near_m: float = 0.03, near_deg: float = 1.0,
                wide_m: float = 0.3, wide_deg: float = 12.0, move_share: float = 0.0, move_m: float = 1.2
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Training starts for pairs whose scan 2 lies at ``poses`` (B, 3) in scan 1's frame, the residuals the
    network answers from them and the moves of scan 2's grids: (starts, residuals, moves), each (B, 3), with
    ``poses * inv(moves) = residuals * starts``.

    A share of the pairs starts at zero motion (a search's first pass), a share near the truth (the last
    passes: residuals of a few cm and a degree, Gaussian), the rest anywhere within ``wide_m`` and
    ``wide_deg`` of it (a start of a search, or an early pass): uniform residuals. ``move_share`` of the
    pairs that do not start at zero have scan 2's grids drawn moved (``move_grids``) by up to ``move_m`` in x
    and y and turned by any heading: a keyframe search warps scan 2's maps by starts a metre and 70 deg
    away, and a CNN's maps moved so far are not the maps of the moved scan, so the head must have seen them.
    """
    poses = np.asarray(poses, np.float64).reshape(-1, 3)
    b = len(poses)
    kind, moved = rng.random(b), rng.random(b)
    res = poses.copy()
    zero = kind < zero_share
    near = ~zero & (kind < zero_share + near_share)
    wide = ~zero & ~near
    move_span = np.array([move_m, move_m, np.pi])
    moves = np.where((~zero & (moved < move_share))[:, None], rng.uniform(-1.0, 1.0, (b, 3)) * move_span, 0.0)
    seen = se2.compose(poses, se2.inverse(moves))
    scale = np.array([near_m, near_m, np.radians(near_deg)])
    res[near] = rng.normal(size=(int(near.sum()), 3)) * scale
    wide_span = np.array([wide_m, wide_m, np.radians(wide_deg)])
    res[wide] = rng.uniform(-1.0, 1.0, size=(int(wide.sum()), 3)) * wide_span
    starts = se2.compose(se2.inverse(res), seen)
    starts[zero] = 0.0
    return starts, res, moves


def move_grids(grids: torch.Tensor, moves: np.ndarray, spans_m) -> torch.Tensor:
    """Grids (B, K, S, S) centred on the robot, channel k spanning ``spans_m[k]`` metres, each drawn as if its
    scan's points were moved by ``moves`` (B, 3) (nearest cell, empty where the grid saw nothing)."""
    c, s = np.cos(moves[:, 2]), np.sin(moves[:, 2])
    g = grids.float()
    out = []
    for k, span in enumerate(spans_m):
        h = float(span) / 2  # grid coordinates: u = x / h, v = -y / h
        # a cell at p shows the input's cell at inv(M) p = R(-theta) (p - t)
        tu = -(c * moves[:, 0] + s * moves[:, 1]) / h
        tv = (c * moves[:, 1] - s * moves[:, 0]) / h
        theta = torch.tensor(np.stack([np.stack([c, -s, tu], 1), np.stack([s, c, tv], 1)], 1), dtype=torch.float32,
                             device=grids.device)
        part = g[:, k:k + 1]
        grid = F.affine_grid(theta, list(part.shape), align_corners=False)
        out.append(F.grid_sample(part, grid, mode="nearest", padding_mode="zeros", align_corners=False))
    return torch.cat(out, 1).to(grids.dtype)


class GridWarp(nn.Module):
    """Stacked pair grids (B, 2K, S, S) and starts (B, 3) -> (B, 3 + U) standardised residual and uncertainty."""

    warps = True  # the trainer draws starts for it; the estimator encodes each scan once

    def __init__(self, input_shape: Sequence[int] = (4, 224, 224), spans_m: Sequence[float] = (15.0, 45.0),
                 channels: Sequence[int] = (8, 16, 32, 32, 128), context_channels: Sequence[int] = (4, 8, 16),
                 warp_after: int = 3, fuse: Sequence[int] = (12, 4), kernel_size: int = 5, stride: int = 2,
                 head_hidden: Sequence[int] = (256,), uncertainty: str = "cholesky", uncertainty_hidden: int = 64,
                 uncertainty_detach: bool = True):
        super().__init__()
        c_in, size = int(input_shape[0]), int(input_shape[1])
        if len(input_shape) != 3 or input_shape[1] != input_shape[2] or c_in % 2:
            raise ValueError(f"gridwarp: input_shape must be (2K, S, S), got {tuple(input_shape)}")
        scales = c_in // 2
        if len(spans_m) != scales:
            raise ValueError(f"gridwarp: {scales} grid scale(s) in the input, {len(spans_m)} spans_m given")
        if not 1 <= warp_after < len(channels):
            raise ValueError(f"gridwarp: warp_after must be in [1, {len(channels) - 1}], got {warp_after}")
        if scales > 1 and len(context_channels) != warp_after:
            raise ValueError(f"gridwarp: context_channels needs {warp_after} widths, got {list(context_channels)}")
        if uncertainty not in UNCERTAINTY_DIMS:
            raise ValueError(f"gridwarp: uncertainty must be one of {list(UNCERTAINTY_DIMS)}, got {uncertainty!r}")
        out = trunk_output_size(size, len(channels), kernel_size, stride)
        if out < 1:
            raise ValueError(f"gridwarp: a {size}-cell grid is too small for {len(channels)} conv layers")
        self.uncertainty = uncertainty
        self.spans_m = tuple(float(v) for v in spans_m)
        widths = [list(channels[:warp_after])] + [list(context_channels)] * (scales - 1)
        self.trunks = nn.ModuleList(conv_trunk(1, w, kernel_size, stride) for w in widths)
        self.split = [w[-1] for w in widths]  # feature channels of each scale
        centres = feature_centres_cells(size, warp_after, kernel_size, stride)
        # metric (x, y) of each feature cell per scale, and metres -> sampling coordinates in [-1, 1]
        xy, to_unit = [], []
        for span in spans_m:
            res = float(span) / size
            x = centres * res - span / 2  # column -> +x
            y = span / 2 - centres * res  # row -> -y
            xx, yy = np.meshgrid(x, y)  # (N, N), rows then columns
            xy.append(np.stack([xx, yy], -1))
            # grid_sample, align_corners=True: -1 and 1 are the centres of the first and last feature cells
            to_unit.append([2.0 / (res * (centres[-1] - centres[0])), x[0], y[0]])
        # kept out of the buffers: a bf16 copy of the model must still sample at float32 positions
        self._cell_xy = torch.tensor(np.stack(xy), dtype=torch.float32)
        self._to_unit = [tuple(float(v) for v in u) for u in to_unit]
        # the 1 x 1 fusion of the stacked maps, split: scan 1's maps through ``proj_a`` (all scales, with the bias)
        # plus scan 2's warped ones through ``proj_b`` (per scale, no bias). A 1 x 1 map without a bias commutes
        # with the bilinear warp, so a search projects each scan once and warps ``fuse`` channels, not C.
        if len(fuse) != scales:
            raise ValueError(f"gridwarp: fuse needs a width per grid scale ({scales}), got {list(fuse)}")
        self.fuse_split = [int(w) for w in fuse]
        self.proj_a = nn.Conv2d(sum(self.split), sum(self.fuse_split), 1)
        self.proj_b = nn.ModuleList(nn.Conv2d(c, w, 1, bias=False) for c, w in zip(self.split, self.fuse_split))
        self.rest = conv_trunk(sum(self.fuse_split), channels[warp_after:], kernel_size, stride)
        layers: list[nn.Module] = [nn.Flatten()]
        width = channels[-1] * out * out
        for h in head_hidden:
            layers += [nn.Linear(width, h), nn.ReLU(inplace=True)]
            width = h
        self.mlp = nn.Sequential(*layers)
        self.out, self.unc = pose_outputs(width, uncertainty, uncertainty_hidden)
        self.detach = bool(uncertainty_detach)

    def encode(self, grids: torch.Tensor) -> torch.Tensor:
        """One scan's grids (B, K, S, S), a scale a channel -> its feature maps (B, C, N, N), the scales stacked."""
        grids = grids.to(self.out.weight.dtype)
        return torch.cat([t(grids[:, k:k + 1]) for k, t in enumerate(self.trunks)], 1)

    def project(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A scan's feature maps as the pair's first scan and as its second (warped later): (B, F, N, N) each."""
        return self.proj_a(features), self._as_second(features)

    def _as_second(self, features: torch.Tensor) -> torch.Tensor:
        parts = torch.split(features, self.split, 1)
        return torch.cat([p(x) for p, x in zip(self.proj_b, parts)], 1)

    def warp(self, maps: torch.Tensor, poses: torch.Tensor) -> torch.Tensor:
        """Scan 2's projected maps (B, F, N, N) as scan 1's frame sees them when scan 2 lies at ``poses`` (B, 3)."""
        poses = poses.float()
        if self._cell_xy.device != poses.device:
            self._cell_xy = self._cell_xy.to(poses.device)
        c, s = torch.cos(poses[:, 2]), torch.sin(poses[:, 2])
        out = []
        for k, part in enumerate(torch.split(maps, self.fuse_split, 1)):
            # the map of scan 1's cell at p is scan 2's at inv(T) p = R^T (p - t)
            d = self._cell_xy[k][None] - poses[:, None, None, :2]  # (B, N, N, 2)
            qx = c[:, None, None] * d[..., 0] + s[:, None, None] * d[..., 1]
            qy = -s[:, None, None] * d[..., 0] + c[:, None, None] * d[..., 1]
            scale, x0, y0 = self._to_unit[k]
            grid = torch.stack([(qx - x0) * scale - 1.0, (y0 - qy) * scale - 1.0], -1)  # (col, row) in [-1, 1]
            out.append(F.grid_sample(part, grid.to(part.dtype), mode="bilinear", padding_mode="zeros",
                                     align_corners=True))
        return torch.cat(out, 1)

    def head(self, a0: torch.Tensor, b1: torch.Tensor, start: torch.Tensor | None = None) -> torch.Tensor:
        """Scan 1's and scan 2's projected maps (``project``) and the estimate so far (B, 3; None: zero motion)
        -> (B, 3 + U): the standardised residual and its covariance parameters."""
        if start is not None:
            b1 = self.warp(b1, start)
        h = self.mlp(self.rest(torch.relu(a0 + b1)))
        mean = self.out(h)
        if self.unc is None:
            return mean
        return torch.cat([mean, self.unc(h.detach() if self.detach else h)], dim=1)

    def forward(self, x: torch.Tensor, start: torch.Tensor | None = None) -> torch.Tensor:
        return self.head(self.proj_a(self.encode(x[:, 0::2])), self._as_second(self.encode(x[:, 1::2])), start)


@register("gridwarp", encoder="grid-context",
          description="each scan encoded once; a pass warps scan 2's feature maps and runs a small head")
def gridwarp(*, input_shape=(4, 224, 224), spans_m=(15.0, 45.0), channels=(8, 16, 32, 32, 128),
             context_channels=(4, 8, 16), warp_after=3, fuse=(12, 4), kernel_size=5, stride=2, head_hidden=(256,),
             uncertainty="cholesky", uncertainty_hidden=64, uncertainty_detach=True) -> GridWarp:
    """``spans_m``: metres of each grid scale (the encoder's span_m and context_span_m); ``channels``: conv
    widths of the 15 m trunk and, after ``warp_after`` of them, of the pair head; ``context_channels``: the
    45 m trunk's; ``fuse``: channels of the 1 x 1 fusion of the stacked feature maps, per scale."""
    return GridWarp(tuple(input_shape), tuple(spans_m), tuple(channels), tuple(context_channels), int(warp_after),
                    tuple(fuse), kernel_size, stride, tuple(head_hidden), uncertainty, uncertainty_hidden,
                    uncertainty_detach)
