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

from collections.abc import Sequence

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


@numba.njit(cache=True, nogil=True)
def _stamp(g, first, step, size, ranges, angles, c, si, tx, ty, half_span, res, half_w):
    """One scan's hits into the grid of cells ``g[first + k * step]`` (k row-major over ``size`` x ``size``), its
    points mapped by the rotation (c, si) and translation (tx, ty); a point mapped to a non-finite place (a
    non-finite pose) is skipped. Stamped centres are marked 2 (so a footprint is stamped once): ``_settle``."""
    big_r = (half_w.shape[0] - 1) // 2
    for k in range(ranges.shape[0]):
        r = ranges[k]
        a = angles[k]
        if not (np.isfinite(r) and np.isfinite(a)):
            continue
        px = r * np.cos(a)
        py = r * np.sin(a)
        x = c * px - si * py + tx
        y = si * px + c * py + ty
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        col_f = np.floor((x + half_span) / res)
        row_f = np.floor((half_span - y) / res)
        # far outside: the footprint cannot reach the grid (also guards the int cast)
        if col_f < -big_r - 1 or col_f > size + big_r or row_f < -big_r - 1 or row_f > size + big_r:
            continue
        ri = int(row_f)
        ci = int(col_f)
        if big_r <= ri < size - big_r and big_r <= ci < size - big_r:
            centre = ri * size + ci
            if g[first + centre * step] >= 2:
                continue  # this cell's footprint is already stamped
            for d in range(2 * big_r + 1):
                w = half_w[d]
                base = centre + (d - big_r) * size
                for cc in range(base - w, base + w + 1):
                    g[first + cc * step] |= 1
            g[first + centre * step] = 2
        else:
            for d in range(2 * big_r + 1):
                rr = ri - big_r + d
                if rr < 0 or rr >= size:
                    continue
                w = half_w[d]
                lo = max(ci - w, 0)
                hi = min(ci + w + 1, size)
                for cc in range(rr * size + lo, rr * size + hi):
                    g[first + cc * step] |= 1


@numba.njit(cache=True, nogil=True)
def _settle(g):
    for k in range(g.shape[0]):
        g[k] = g[k] != 0  # centre marks (2) back to occupied (1)


@numba.njit(parallel=True, cache=True, nogil=True)
def _raster_kernel(out, ranges, angles, poses, half_span, res, half_w):
    n = ranges.shape[0]
    size = out.shape[1]
    for s in numba.prange(n):
        g = out[s].reshape(size * size)  # flat view: index arithmetic beats row views
        g[:] = 0
        _stamp(g, 0, 1, size, ranges[s], angles[s], np.cos(poses[s, 2]), np.sin(poses[s, 2]), poses[s, 0],
               poses[s, 1], half_span, res, half_w)
        _settle(g)


@numba.njit(parallel=True, cache=True, nogil=True)
def _pair_kernel(out, size, r0, a0, r1, a1, poses, half_span, res, half_w, channels_last):
    """Pair ``s``'s grids into ``out[s]`` (a C-contiguous uint8 row): channel 2k its first scan in grid k, 2k + 1 its
    second through ``poses[s]`` (zero: as it is, exactly); grid k of ``half_span`` / ``res`` / ``half_w`` (its
    footprint rows, padded with -1 to the widest grid's: a row of -1 stamps nothing)."""
    n = r0.shape[0]
    grids = half_span.shape[0]
    cells = size * size
    chans = 2 * grids
    step = chans if channels_last else 1
    for s in numba.prange(n):
        g = out[s]
        g[:] = 0
        c, si = np.cos(poses[s, 2]), np.sin(poses[s, 2])
        for k in range(grids):
            first = 2 * k if channels_last else 2 * k * cells
            _stamp(g, first, step, size, r0[s], a0[s], 1.0, 0.0, 0.0, 0.0, half_span[k], res[k], half_w[k])
            first = 2 * k + 1 if channels_last else (2 * k + 1) * cells
            _stamp(g, first, step, size, r1[s], a1[s], c, si, poses[s, 0], poses[s, 1], half_span[k], res[k], half_w[k])
        _settle(g)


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
    p = np.zeros((n, 3)) if poses is None else np.asarray(poses, np.float64)  # zero: the points exactly as they are
    if p.ndim == 1:
        p = np.broadcast_to(p, (n, 3))
    if p.shape != (n, 3) or not np.all(np.isfinite(p)):
        raise ValidationError(f"rasterize: poses must be finite (N, 3) = ({n}, 3), got {np.shape(poses)}")
    p = np.ascontiguousarray(p)
    shape = (n, spec.size_cells, spec.size_cells)
    if out is None:
        out = np.empty(shape, np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise ValidationError(f"rasterize: out must be C-contiguous uint8 {shape}, got {out.dtype} {out.shape}")
    _raster_kernel(out, r, a, p, spec.span_m / 2, spec.resolution_m,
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


def rasterize_pairs(ranges0, angles0, ranges1, angles1, spec: GridSpec | Sequence[GridSpec] | None = None,
                    out=None, poses=None, channels_last: bool = False, where: str = "rasterize_pairs") -> np.ndarray:
    """Pair grids: scans (M, B0) and (M, B1) -> (M, 2, S, S) uint8.

    Channel 0 is the first (previous) scan, channel 1 the second (current),
    each in its own robot frame, as in the first paper. ``spec``: one grid, or
    several of the same size (K): channels 2k and 2k + 1 are the pair in grid
    k, (M, 2K, S, S). ``poses`` (M, 3), optional: each second scan drawn
    through its pose (its points ``p`` become ``R(theta) p + t``: the pair a
    search re-draws, without moving the scan first; a non-finite pose draws
    nothing of its scan). ``channels_last``: (M, S, S, 2K), the layout a
    network runs in on the CPU. ``out``: an optional C-contiguous uint8 array
    of that shape to fill (reusing one avoids page faults on every batch).
    ``where`` names the caller in errors.
    """
    specs = (GridSpec(),) if spec is None else (spec,) if isinstance(spec, GridSpec) else tuple(spec)
    if not specs:
        raise ValidationError(f"{where}: no grid to draw the pairs in")
    size = specs[0].size_cells
    if any(g.size_cells != size for g in specs):
        raise ValidationError(f"{where}: grids of different sizes {[g.size_cells for g in specs]}")
    r0, a0, _ = as_scan_batch(ranges0, angles0, f"{where} (scan 0)")
    r1, a1, _ = as_scan_batch(ranges1, angles1, f"{where} (scan 1)")
    m = len(r0)
    if len(r1) != m:
        raise ValidationError(f"{where}: {m} first scans but {len(r1)} second scans")
    if poses is not None and np.shape(poses) != (m, 3):
        raise ValidationError(f"{where}: poses must be (M, 3) = ({m}, 3), got {np.shape(poses)}")
    chans = 2 * len(specs)
    shape = (m, size, size, chans) if channels_last else (m, chans, size, size)
    if out is None:
        out = np.empty(shape, np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise ValidationError(f"{where}: out must be C-contiguous uint8 {shape}, got {out.dtype} {out.shape}")
    rows = [disk_offsets(_radius_cells(g)) for g in specs]
    half_w = np.full((len(specs), max(len(w) for w in rows)), -1, np.int64)
    for k, w in enumerate(rows):
        pad = (half_w.shape[1] - len(w)) // 2
        half_w[k, pad: pad + len(w)] = w
    p = np.zeros((m, 3)) if poses is None else np.ascontiguousarray(poses, np.float64)
    _pair_kernel(out.reshape(m, -1), size, r0, a0, r1, a1, p, np.array([g.span_m / 2 for g in specs]),
                 np.array([g.resolution_m for g in specs]), half_w, channels_last)
    return out
