"""The reference scan as a lookup table: a likelihood field (Olson 2009, Sec. III).

E. Olson, "Real-time correlative scan matching", ICRA 2009. The reference
scan's hits are rendered into a grid whose cell holds the likelihood of a
query point landing there, ``Q * exp(-d^2 / (2 sigma^2))`` with ``d`` the
distance from the cell centre to the nearest reference surface, cut to zero
beyond ``cutoff * sigma``. Values are integers (``0..QMAX``), so scores are
exact integer sums and the exhaustive and the branch-and-bound search agree to
the last bit.

Steps:
1. reference points -> segments: consecutive points closer than a gap are
   joined (a wall, not a string of beads); isolated points stay points;
2. the table's extent: the points' bounding box plus the blur and a pad that
   keeps every lookup of the search inside the table;
3. render: every segment raises the cells near it to its likelihood (max);
4. ``max_pyramid``: the precomputed max-pooled grids of the branch and bound
   (Hess et al., "Real-time loop closure in 2D LIDAR SLAM", ICRA 2016).

Metres <-> cells go through ``gridodom.grid.GridSpec``: the table is the
top-left ``H x W`` corner of a square GridSpec grid (same row/column
orientation as the network's grids: column grows with +x, row with -y).
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import numba as nb
import numpy as np

from gridodom.errors import ValidationError
from gridodom.grid import GridSpec

__all__ = ["QMAX", "LikelihoodField", "build_likelihood_field", "max_pyramid", "box_max_levels", "box_size_chain",
           "reference_segments"]

QMAX = 32767  # table value of a cell on a reference surface; int32 sums stay exact
MAX_TABLE_CELLS = 60_000_000  # refuse absurd tables (a mistyped resolution) instead of swapping


@dataclass(frozen=True)
class LikelihoodField:
    """A likelihood table over a rectangle of the reference frame.

    table:  (H, W) uint16, ``QMAX`` on a reference surface, 0 far from it
    spec:   the square GridSpec whose top-left ``H x W`` corner the table is
    centre: the ``centre`` argument of ``spec``'s conversions
    affine: (2, 3) float64, continuous (row, col) = affine[:, :2] @ (x, y) + affine[:, 2],
            taken from ``spec.metres_to_cells`` (for the numba kernels)
    pad_cells: cells of margin around the blurred reference points
    """

    table: np.ndarray
    spec: GridSpec
    centre: tuple[float, float]
    affine: np.ndarray
    pad_cells: int
    sigma_m: float

    @property
    def resolution_m(self) -> float:
        return self.spec.resolution_m

    @property
    def shape(self) -> tuple[int, int]:
        return self.table.shape

    def metres_to_cells(self, xy) -> np.ndarray:
        """Continuous (row, col) table coordinates of points (..., 2) in metres."""
        return self.spec.metres_to_cells(xy, self.centre)

    def cells_to_metres(self, rc) -> np.ndarray:
        """Metric (x, y) of continuous table coordinates (..., 2)."""
        return self.spec.cells_to_metres(rc, self.centre)

    def lookup(self, xy) -> np.ndarray:
        """Table values (float, 0..QMAX) at the cells holding points (..., 2); 0 outside."""
        rc = np.floor(self.metres_to_cells(xy)).astype(np.int64)
        h, w = self.table.shape
        inside = (rc[..., 0] >= 0) & (rc[..., 0] < h) & (rc[..., 1] >= 0) & (rc[..., 1] < w)
        out = np.zeros(rc.shape[:-1], np.float64)
        out[inside] = self.table[rc[..., 0][inside], rc[..., 1][inside]]
        return out


def _affine_of(spec: GridSpec, centre) -> np.ndarray:
    """The linear map of ``spec.metres_to_cells`` as a (2, 3) matrix (read off, not re-derived)."""
    probe = spec.metres_to_cells(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), centre)
    b = probe[0]
    return np.stack([probe[1] - b, probe[2] - b, b], axis=1)  # (2, 3): columns d/dx, d/dy, offset


def reference_segments(points: np.ndarray, max_gap_m: float) -> np.ndarray:
    """(S, 4) segments ``(x0, y0, x1, y1)``: consecutive points within ``max_gap_m`` joined.

    Points are taken in scan order. A point joined to neither neighbour becomes
    a zero-length segment, so every point is covered.
    """
    p = np.asarray(points, np.float64).reshape(-1, 2)
    if len(p) == 0:
        return np.zeros((0, 4))
    if max_gap_m <= 0 or len(p) == 1:
        return np.concatenate([p, p], axis=1)
    gap = np.linalg.norm(np.diff(p, axis=0), axis=1)
    join = gap <= max_gap_m  # (M - 1,)
    segs = [np.concatenate([p[:-1][join], p[1:][join]], axis=1)]
    covered = np.zeros(len(p), bool)
    covered[:-1] |= join
    covered[1:] |= join
    lone = p[~covered]
    segs.append(np.concatenate([lone, lone], axis=1))
    return np.concatenate(segs)


LUT_STEP = 1.0 / 4096  # table values are looked up at x = d^2 / (2 sigma^2) rounded to this step


@functools.lru_cache(maxsize=8)
def _value_lut(cutoff_sigmas: float) -> np.ndarray:
    """``round(QMAX * exp(-x))`` at ``x = i * LUT_STEP`` up to the cutoff (exp once, not per cell)."""
    n = int(np.ceil(0.5 * cutoff_sigmas**2 / LUT_STEP)) + 2
    return np.floor(QMAX * np.exp(-np.arange(n) * LUT_STEP) + 0.5).astype(np.uint16)


@nb.njit(cache=True, inline="always")
def _splat(table, r0, c0, r1, c1, cutoff_cells, cut2, scale, lut):
    """Raise the cells near segment (r0, c0)-(r1, c1) (continuous cell coordinates) to its likelihood."""
    h, w = table.shape
    dr, dc = r1 - r0, c1 - c0
    len2 = dr * dr + dc * dc
    inv_len2 = 1.0 / len2 if len2 > 0.0 else 0.0
    rmin = max(int(np.floor(min(r0, r1) - cutoff_cells)), 0)
    rmax = min(int(np.ceil(max(r0, r1) + cutoff_cells)), h - 1)
    cmin = max(int(np.floor(min(c0, c1) - cutoff_cells)), 0)
    cmax = min(int(np.ceil(max(c0, c1) + cutoff_cells)), w - 1)
    for r in range(rmin, rmax + 1):
        pr = r + 0.5 - r0  # cell centre relative to the segment start
        for c in range(cmin, cmax + 1):
            pc = c + 0.5 - c0
            t = min(max((pr * dr + pc * dc) * inv_len2, 0.0), 1.0)
            er = pr - t * dr
            ec = pc - t * dc
            d2 = er * er + ec * ec
            if d2 <= cut2:
                v = lut[int(d2 * scale + 0.5)]
                if v > table[r, c]:
                    table[r, c] = v


@nb.njit(cache=True, nogil=True)
def _render(table, seg_rc, sigma_cells, cutoff_cells, lut):
    """Max-splat the Gaussian likelihood of segments (S, 4) given in continuous (row, col) coordinates."""
    cut2 = cutoff_cells * cutoff_cells
    scale = 4096.0 / (2.0 * sigma_cells * sigma_cells)  # d^2 / (2 sigma^2) / LUT_STEP
    for s in range(seg_rc.shape[0]):
        _splat(table, seg_rc[s, 0], seg_rc[s, 1], seg_rc[s, 2], seg_rc[s, 3], cutoff_cells, cut2, scale, lut)
    return table


@nb.njit(cache=True, nogil=True)
def _render_polyline(table, rc, max_gap_cells, sigma_cells, cutoff_cells, lut):
    """``_render(reference_segments(points))`` without building the segments: points (M, 2) in cells."""
    cut2 = cutoff_cells * cutoff_cells
    scale = 4096.0 / (2.0 * sigma_cells * sigma_cells)
    m = rc.shape[0]
    g2 = max_gap_cells * max_gap_cells
    joined_prev = False
    for i in range(m):
        joined_next = False
        if i + 1 < m and max_gap_cells > 0.0:
            dr = rc[i + 1, 0] - rc[i, 0]
            dc = rc[i + 1, 1] - rc[i, 1]
            joined_next = dr * dr + dc * dc <= g2
        if joined_next:
            _splat(table, rc[i, 0], rc[i, 1], rc[i + 1, 0], rc[i + 1, 1], cutoff_cells, cut2, scale, lut)
        elif not joined_prev:
            _splat(table, rc[i, 0], rc[i, 1], rc[i, 0], rc[i, 1], cutoff_cells, cut2, scale, lut)
        joined_prev = joined_next
    return table


def build_likelihood_field(points, resolution_m: float, sigma_m: float, pad_cells: int = 0,
                           cutoff_sigmas: float = 3.0, segment_max_gap_m: float = 0.0) -> LikelihoodField:
    """The likelihood field of reference points (M, 2) (metres, reference frame).

    ``pad_cells`` cells of zeros surround the blurred points (the search
    relies on it to skip bounds checks). Raises ValidationError for bad input.
    """
    p = np.asarray(points, np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValidationError(f"build_likelihood_field: points must be (M, 2), got {p.shape}")
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) == 0:
        raise ValidationError("build_likelihood_field: no finite reference point")
    if not (resolution_m > 0 and sigma_m > 0 and pad_cells >= 0):
        raise ValidationError(
            f"build_likelihood_field: need resolution_m > 0, sigma_m > 0, pad_cells >= 0; got "
            f"{resolution_m}, {sigma_m}, {pad_cells}")
    res = float(resolution_m)
    cutoff_m = cutoff_sigmas * sigma_m
    margin = cutoff_m + (pad_cells + 1) * res
    lo, hi = p.min(axis=0), p.max(axis=0)
    x0, y1 = lo[0] - margin, hi[1] + margin  # top-left corner
    w = int(np.ceil((hi[0] + margin - x0) / res))
    h = int(np.ceil((y1 - (lo[1] - margin)) / res))
    if h * w > MAX_TABLE_CELLS:
        raise ValidationError(
            f"build_likelihood_field: table of {h} x {w} cells at {res} m is too large; "
            "raise resolution_m or cap the range (max_range_m)")
    size = max(h, w, 2)
    spec = GridSpec(size_cells=size, span_m=size * res, robot_radius_m=0.0)
    centre = (x0 + spec.span_m / 2, y1 - spec.span_m / 2)  # puts the spec's top-left corner at (x0, y1)
    affine = _affine_of(spec, centre)
    table = np.zeros((h, w), np.uint16)
    # the map is affine, so segments of the points' cell coordinates are the cells of the segments
    rc = p @ affine[:, :2].T + affine[:, 2]  # spec.metres_to_cells(p, centre), through its affine map
    _render_polyline(table, rc, segment_max_gap_m / res,
                     sigma_m / res, cutoff_m / res, _value_lut(cutoff_sigmas))
    return LikelihoodField(table, spec, centre, affine, int(pad_cells), float(sigma_m))


def _box_levels(table, sizes, src, out, tmp):
    """(L, H * W): level ``i`` holds the max of ``table`` over the ``sizes[i]``-square starting at each cell.

    ``sizes[0] == 1`` (the table); level ``i > 0`` comes from level ``src[i] < i``, whose size ``m``
    satisfies ``m < n <= 2 m`` (``n = sizes[i]``): the two ``m``-intervals at ``r`` and ``r + n - m``
    cover ``[r, r + n)`` exactly. Cells beyond the table count as 0 (values are >= 0). Flat
    contiguous ``np.maximum`` passes (SIMD), two per level.
    """
    h, w = table.shape
    hw = h * w
    out[0] = table.reshape(hw)
    t2 = tmp.reshape(h, w)
    for i in range(1, len(sizes)):
        s = int(sizes[i] - sizes[src[i]])
        a, b = out[src[i]], out[i]
        lim = max(h - s, 0) * w  # rows r and r + s; the last s rows keep their own
        np.maximum(a[:lim], a[s * w: s * w + lim], out=tmp[:lim])
        tmp[lim:] = a[lim:]
        if s < w:  # then columns c and c + s; the last s columns of each row keep their own
            np.maximum(tmp[: hw - s], tmp[s:], out=b[: hw - s])
            b.reshape(h, w)[:, w - s:] = t2[:, w - s:]
        else:
            b[:] = tmp
    return out


def box_size_chain(sizes) -> tuple[np.ndarray, np.ndarray]:
    """Sorted box sizes (with 1 and any doubling steps needed added) and, per size, its source level."""
    want = sorted({1} | {int(n) for n in sizes if int(n) >= 1})
    chain = [1]
    for n in want[1:]:
        while 2 * chain[-1] < n:
            chain.append(2 * chain[-1])
        if n > chain[-1]:
            chain.append(n)
    src = np.zeros(len(chain), np.int64)
    for i in range(1, len(chain)):
        j = i - 1
        while j > 0 and 2 * chain[j - 1] >= chain[i]:  # the smallest source that still covers: any works
            j -= 1
        src[i] = j
    return np.array(chain, np.int64), src


_scratch = threading.local()


def _buffers(n_lev: int, hw: int, dtype, reuse: bool):
    """(n_lev, hw) levels and (hw,) scratch; with ``reuse`` from a per-thread pool that only grows.

    Fresh multi-megabyte arrays cost their page faults on every call (about as much as the
    max passes themselves); the pool pays them once.
    """
    if not reuse:
        return np.empty((n_lev, hw), dtype), np.empty(hw, dtype)
    need = (n_lev + 1) * hw
    buf = getattr(_scratch, "buf", None)
    if buf is None or buf.dtype != dtype or buf.size < need:
        buf = np.empty(max(need, int(1.25 * need)), dtype)
        _scratch.buf = buf
    return buf[: n_lev * hw].reshape(n_lev, hw), buf[n_lev * hw: need]


def box_max_levels(table: np.ndarray, sizes, reuse: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Max of ``table`` over squares of each of ``sizes`` (and 1): ((L, H, W) levels, (L,) sizes).

    Level ``i`` holds at ``(r, c)`` the max over ``[r, r + n_i) x [c, c + n_i)``, cells beyond the
    table counting as 0 (like ``max_pyramid``, which is the case ``sizes = 2^h``). With ``reuse``
    the levels live in a per-thread buffer that the next ``reuse`` call overwrites (for a caller
    that is done with them by then, like ``match``).
    """
    chain, src = box_size_chain(sizes)
    t = np.ascontiguousarray(table)
    h, w = t.shape
    out, tmp = _buffers(len(chain), h * w, t.dtype, reuse)
    return _box_levels(t, chain, src, out, tmp).reshape(len(chain), h, w), chain


def max_pyramid(table: np.ndarray, depth: int) -> np.ndarray:
    """(depth, H, W): level ``h`` holds the max of ``table`` over ``[r, r + 2^h) x [c, c + 2^h)``.

    Level 0 is the table itself. Cells beyond the table count as 0.
    """
    if depth < 1:
        raise ValidationError(f"max_pyramid: depth must be >= 1, got {depth}")
    t = np.ascontiguousarray(table)
    sizes = np.array([1 << g for g in range(depth)], np.int64)
    src = np.maximum(np.arange(depth, dtype=np.int64) - 1, 0)
    h, w = t.shape
    out, tmp = _buffers(depth, h * w, t.dtype, False)
    return _box_levels(t, sizes, src, out, tmp).reshape(depth, h, w)
