"""``GridSpec``: the one owner of metres <-> cells and of the grid's axis orientation.

A grid is a square of ``size_cells`` x ``size_cells`` cells spanning
``span_m`` metres, centred on the robot (or on a chosen centre point).

Orientation, fixed here and tested: column index grows with +x (robot
forward), row index grows with -y (robot left is up). Shown with
``imshow(grid, origin="upper")`` the picture is the usual map view with x to
the right and y up. Cell (row, col) covers
``x in [x0 + col * res, x0 + (col + 1) * res)`` and
``y in (y1 - (row + 1) * res, y1 - row * res]``, where ``x0 = cx - span/2`` and
``y1 = cy + span/2``.

The rasterizer, the correlative scan matcher and the plots all use this, so
the network and the baseline see the same world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridodom.errors import ValidationError

__all__ = ["GridSpec"]


@dataclass(frozen=True)
class GridSpec:
    """Square grid geometry: ``size_cells`` cells along each axis over ``span_m`` metres."""

    size_cells: int = 224  # cells per side (the first paper: 224)
    span_m: float = 15.0  # metres per side (the first paper: 15 m)
    robot_radius_m: float = 0.2  # hits are inflated by this radius when rasterized

    def __post_init__(self):
        if not (isinstance(self.size_cells, (int, np.integer)) and self.size_cells >= 2):
            raise ValidationError(f"GridSpec.size_cells must be an integer >= 2, got {self.size_cells}")
        if not (np.isfinite(self.span_m) and self.span_m > 0):
            raise ValidationError(f"GridSpec.span_m must be > 0, got {self.span_m}")
        if not (np.isfinite(self.robot_radius_m) and 0 <= self.robot_radius_m < self.span_m / 2):
            raise ValidationError(
                f"GridSpec.robot_radius_m must be in [0, span_m / 2), got {self.robot_radius_m}"
            )

    @property
    def resolution_m(self) -> float:
        """Edge length of one cell in metres."""
        return self.span_m / self.size_cells

    @property
    def shape(self) -> tuple[int, int]:
        return (self.size_cells, self.size_cells)

    @property
    def inflation_cells(self) -> float:
        """The robot radius in cells."""
        return self.robot_radius_m / self.resolution_m

    def to_dict(self) -> dict:
        return {"size_cells": int(self.size_cells), "span_m": float(self.span_m),
                "robot_radius_m": float(self.robot_radius_m)}

    def metres_to_cells(self, xy, centre=(0.0, 0.0)) -> np.ndarray:
        """Continuous cell coordinates (row, col) of points (..., 2) in metres.

        Integer parts are the cell indices; (0.5, 0.5) is the centre of cell (0, 0).
        Points outside the grid map outside [0, size_cells).
        """
        xy = np.asarray(xy, dtype=np.float64)
        half = self.span_m / 2
        col = (xy[..., 0] - (centre[0] - half)) / self.resolution_m
        row = ((centre[1] + half) - xy[..., 1]) / self.resolution_m
        return np.stack([row, col], axis=-1)

    def cells_to_metres(self, rc, centre=(0.0, 0.0)) -> np.ndarray:
        """Metric (x, y) of continuous cell coordinates (..., 2) (row, col); inverse of the above."""
        rc = np.asarray(rc, dtype=np.float64)
        half = self.span_m / 2
        x = (centre[0] - half) + rc[..., 1] * self.resolution_m
        y = (centre[1] + half) - rc[..., 0] * self.resolution_m
        return np.stack([x, y], axis=-1)

    def cell_index(self, xy, centre=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """Integer (rows, cols) of points (..., 2) and nothing else: no bounds check."""
        rc = np.floor(self.metres_to_cells(xy, centre)).astype(np.int64)
        return rc[..., 0], rc[..., 1]

    def cell_centres(self, centre=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """x of each column's centre and y of each row's centre, both (size_cells,)."""
        i = np.arange(self.size_cells) + 0.5
        half = self.span_m / 2
        xs = (centre[0] - half) + i * self.resolution_m
        ys = (centre[1] + half) - i * self.resolution_m
        return xs, ys

    def extent(self, centre=(0.0, 0.0)) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) in metres, for ``imshow(extent=...)``."""
        half = self.span_m / 2
        return (centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half)
