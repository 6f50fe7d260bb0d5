"""Rasterize lidar scans into local occupancy grids (the first paper's input).

Each scan becomes a ``GridSpec`` grid (default 224 x 224 cells over 15 m)
centred on the robot, hits only (free space is not traced), every hit inflated
by the robot radius. Steps, per scan and in parallel over scans (numba):

1. beam end points ``p = r (cos a, sin a)`` in the robot frame, optionally
   mapped by a pose ``R(theta) p + t`` (to draw a scan in another frame);
2. the hit cell ``(row, col) = floor(GridSpec.metres_to_cells(p))``, so the
   orientation is the one ``GridSpec`` defines (column grows with +x, row
   grows with -y);
3. stamp the disk footprint onto the grid: the hit cell dilated by a disk
   structuring element of radius ``robot_radius_m / resolution_m`` cells,
   i.e. every cell whose centre lies within that radius of the hit cell's
   centre. This is exactly ``cv2.dilate`` of the hit image with
   ``disk_kernel`` (tested), done per hit instead of per pixel, and hits
   whose footprint reaches into the grid from outside still count.

Output is uint8 (0 / 1); models convert to float themselves.
"""

from __future__ import annotations

import numba
import numpy as np

from gridodom.errors import ValidationError
from gridodom.grid import GridSpec

__all__ = ["disk_offsets", "disk_kernel", "rasterize", "rasterize_points", "rasterize_pairs", "as_scan_batch"]

# Squared-radius slack so that a footprint radius of exactly k cells includes offset k.
_EPS = 1e-9


def _radius_cells(spec: GridSpec) -> float:
    return spec.robot_radius_m / spec.resolution_m


def disk_offsets(radius_cells: float) -> np.ndarray:
    """Half-widths of the disk footprint: (2R + 1,) int, entry ``dr + R`` for row offset ``dr``.

    Offset (dr, dc) belongs to the disk when ``dr**2 + dc**2 <= radius_cells**2``,
    so row ``dr`` covers columns ``-w .. w`` with ``w = floor(sqrt(r**2 - dr**2))``.
    """
    if not (np.isfinite(radius_cells) and radius_cells >= 0):
        raise ValidationError(f"disk radius must be >= 0 cells, got {radius_cells}")
    big_r = int(np.floor(radius_cells + _EPS))
    dr = np.arange(-big_r, big_r + 1)
    return np.floor(np.sqrt(np.maximum(radius_cells**2 - dr**2 + _EPS, 0.0))).astype(np.int64)


def disk_kernel(radius_cells: float) -> np.ndarray:
    """The same footprint as a (2R + 1, 2R + 1) uint8 structuring element (for ``cv2.dilate``)."""
    half = disk_offsets(radius_cells)
    big_r = len(half) // 2
    k = np.zeros((2 * big_r + 1, 2 * big_r + 1), np.uint8)
    for i, w in enumerate(half):
        k[i, big_r - w : big_r + w + 1] = 1
    return k


@numba.njit(parallel=True, cache=True, nogil=True)
def _raster_kernel(out, ranges, angles, poses, use_pose, half_span, res, half_w):
    n, b = ranges.shape
    size = out.shape[1]
    big_r = (half_w.shape[0] - 1) // 2
    for s in numba.prange(n):
        g = out[s].reshape(size * size)  # flat view: index arithmetic beats row views
        g[:] = 0
        if use_pose:
            c = np.cos(poses[s, 2])
            si = np.sin(poses[s, 2])
            tx = poses[s, 0]
            ty = poses[s, 1]
        else:
            c = 1.0
            si = 0.0
            tx = 0.0
            ty = 0.0
        for k in range(b):
            r = ranges[s, k]
            a = angles[s, k]
            if not (np.isfinite(r) and np.isfinite(a)):
                continue
            px = r * np.cos(a)
            py = r * np.sin(a)
            x = c * px - si * py + tx
            y = si * px + c * py + ty
            col_f = np.floor((x + half_span) / res)
            row_f = np.floor((half_span - y) / res)
            # far outside: the footprint cannot reach the grid (also guards the int cast)
            if col_f < -big_r - 1 or col_f > size + big_r or row_f < -big_r - 1 or row_f > size + big_r:
                continue
            ri = int(row_f)
            ci = int(col_f)
            if big_r <= ri < size - big_r and big_r <= ci < size - big_r:
                centre = ri * size + ci
                if g[centre] >= 2:
                    continue  # this cell's footprint is already stamped
                for d in range(2 * big_r + 1):
                    w = half_w[d]
                    base = centre + (d - big_r) * size
                    for cc in range(base - w, base + w + 1):
                        g[cc] |= 1
                g[centre] = 2
            else:
                for d in range(2 * big_r + 1):
                    rr = ri - big_r + d
                    if rr < 0 or rr >= size:
                        continue
                    w = half_w[d]
                    lo = max(ci - w, 0)
                    hi = min(ci + w + 1, size)
                    for cc in range(rr * size + lo, rr * size + hi):
                        g[cc] |= 1
        for k in range(size * size):
            g[k] = g[k] != 0  # centre marks (2) back to occupied (1)


def as_scan_batch(ranges, angles, where="rasterize") -> tuple[np.ndarray, np.ndarray, bool]:
    """(N, B) float64 ranges and angles from (B,) or (N, B) arrays (angles (B,) shared by all scans).

    Returns them contiguous, and whether the input was a single scan; ValidationError naming
    ``where`` for any other shape.
    """
    r = np.asarray(ranges)
    a = np.asarray(angles)
    single = r.ndim == 1
    if single:
        r = r[None]
    if a.ndim == 1:
        a = np.broadcast_to(a, r.shape)
    if r.ndim != 2:
        raise ValidationError(f"{where}: ranges must be (N, B) or (B,), got shape {np.shape(ranges)}")
    if a.shape != r.shape:
        raise ValidationError(f"{where}: angles shape {a.shape} does not match ranges {r.shape}")
    return np.ascontiguousarray(r, np.float64), np.ascontiguousarray(a, np.float64), single


def rasterize(ranges, angles, spec: GridSpec | None = None, poses=None, out=None) -> np.ndarray:
    """Occupancy grids of N scans: (N, B) ranges (m) and angles (rad) -> (N, S, S) uint8.

    NaN (or otherwise non-finite) ranges and angles are skipped. ``poses``
    (N, 3) or (3,), optional: draw scan ``s`` mapped by ``poses[s]`` (its
    points ``p`` become ``R(theta) p + t`` in the grid frame). ``out``: an
    existing C-contiguous (N, S, S) uint8 array to fill (e.g. a channel view
    of a pair batch is not contiguous, so pairs use ``rasterize_pairs``).
    """
    spec = spec or GridSpec()
    r, a, _ = as_scan_batch(ranges, angles)
    n = r.shape[0]
    if poses is None:
        p = np.zeros((n, 3))
        use_pose = False
    else:
        p = np.asarray(poses, np.float64)
        if p.ndim == 1:
            p = np.broadcast_to(p, (n, 3))
        if p.shape != (n, 3) or not np.all(np.isfinite(p)):
            raise ValidationError(f"rasterize: poses must be finite (N, 3) = ({n}, 3), got {np.shape(poses)}")
        p = np.ascontiguousarray(p)
        use_pose = True
    shape = (n, spec.size_cells, spec.size_cells)
    if out is None:
        out = np.empty(shape, np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise ValidationError(f"rasterize: out must be C-contiguous uint8 {shape}, got {out.dtype} {out.shape}")
    _raster_kernel(out, r, a, p, use_pose, spec.span_m / 2, spec.resolution_m,
                   disk_offsets(_radius_cells(spec)))
    return out


def rasterize_points(points, spec: GridSpec | None = None) -> np.ndarray:
    """One grid (S, S) uint8 from end points (M, 2) in metres (grid frame)."""
    pts = np.asarray(points, np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValidationError(f"rasterize_points: expected (M, 2) points, got {pts.shape}")
    r = np.hypot(pts[:, 0], pts[:, 1])
    a = np.arctan2(pts[:, 1], pts[:, 0])
    return rasterize(r[None], a[None], spec)[0]


def rasterize_pairs(ranges0, angles0, ranges1, angles1, spec: GridSpec | None = None,
                    out=None) -> np.ndarray:
    """Two-channel pair grids: scans (M, B0) and (M, B1) -> (M, 2, S, S) uint8.

    Channel 0 is the first (previous) scan, channel 1 the second (current),
    each in its own robot frame, as in the first paper. ``out``: an optional
    C-contiguous (M, 2, S, S) uint8 array to fill (reusing one avoids page
    faults on every batch).
    """
    spec = spec or GridSpec()
    r0, a0, _ = as_scan_batch(ranges0, angles0, "rasterize_pairs (scan 0)")
    r1, a1, _ = as_scan_batch(ranges1, angles1, "rasterize_pairs (scan 1)")
    if len(r0) != len(r1):
        raise ValidationError(f"rasterize_pairs: {len(r0)} first scans but {len(r1)} second scans")
    m = len(r0)
    # Interleave the two scans of every pair so that the (2M, S, S) result is the
    # (M, 2, S, S) batch without a copy.
    b = max(r0.shape[1], r1.shape[1])
    r = np.full((m, 2, b), np.nan)
    a = np.full((m, 2, b), np.nan)
    r[:, 0, : r0.shape[1]], a[:, 0, : a0.shape[1]] = r0, a0
    r[:, 1, : r1.shape[1]], a[:, 1, : a1.shape[1]] = r1, a1
    shape = (m, 2, spec.size_cells, spec.size_cells)
    if out is not None and (out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous):
        raise ValidationError(f"rasterize_pairs: out must be C-contiguous uint8 {shape}, got {out.dtype} {out.shape}")
    flat = None if out is None else out.reshape(2 * m, *shape[2:])
    grids = rasterize(r.reshape(2 * m, b), a.reshape(2 * m, b), spec, out=flat)
    return grids.reshape(shape)
