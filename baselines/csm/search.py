"""Searching the window of candidate poses: exhaustive (the reference) and exact branch and bound.

E. Olson, "Real-time correlative scan matching", ICRA 2009; the branch and
bound over precomputed max-pooled grids follows W. Hess et al., "Real-time
loop closure in 2D LIDAR SLAM", ICRA 2016 (Cartographer's
FastCorrelativeScanMatcher2D), extended here to branch over headings too.

Steps (each a function, testable alone):
1. ``search_window``: the lattice of candidates around the initial guess:
   headings ``init.theta + k * step`` (``|k| <= K``, the step small enough that
   the farthest query point moves about one cell) and translations
   ``init.xy + (dc * res, -dr * res)`` with ``|dr|, |dc| <= L`` cells;
2. ``discretize``: the query rotated by every heading, moved by ``init.xy`` and
   cut to table cells; points that cannot reach the reference at any offset
   are dropped (they score 0 everywhere, so nothing changes);
3. score candidates: candidate ``(k, dr, dc)`` scores ``sum_j T[r_kj + dr, c_kj + dc]``,
   an exact integer;
4. pick the best: the highest score, ties to the smallest ``(k, dr, dc)`` in
   lexicographic order (shifted indices ``k + K``, ``dr + L``, ``dc + L``), in
   both searches.

Branch and bound. A node is a block of ``2^a`` headings and ``2^h x 2^h``
offsets. Between the block's representative heading ``k_c`` and any heading
of the block a point at range ``rho`` moves by at most
``E = ceil(rho_max * 2 sin(span * step / 2) / res)`` cells, so every candidate
of the node puts point ``j`` inside the ``(2^h + 2E)``-cell square that starts
``E`` cells before its cell at ``k_c`` shifted by the block's first offset; the
max-pooled grid of the next power of two bounds it. The sum of those bounds is
an upper bound of every candidate in the node; at ``a = h = 0`` it is the
exact score. A node is pruned when its bound is below the best score, or equal
to it while its smallest index is not smaller than the best's: with that rule
the search returns the exhaustive search's answer exactly, whatever order it
visits nodes in. Headings are discretised lazily, only where a node needs them.

Tighter bounds, same answer: a point at range ``rho`` moves by
``ceil(rho * 2 sin(span * step / 2) / res)`` cells, so the query's points are
put in a few range classes (quantiles of their ranges) and each class uses its
own blur ``E_c <= E``; and the max-pooled copies of the table (``box_max``)
are built for the square sizes ``2^h + 2 E_c`` the nodes need (a size within
``BOX_SIZE_RATIO`` of a larger one rounds up to it) instead of the next power
of two. With a covariance margin and a large window the leaves are collected in
a second search pruned against the optimum found by a plain first one.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from baselines.csm.lookup import QMAX, LikelihoodField, box_max_levels
from gridodom import se2

__all__ = ["SearchWindow", "QueryCells", "ScorePrior", "score_prior", "search_window", "discretize",
           "exhaustive_scores", "best_of_volume", "BoxMax", "box_max", "branch_and_bound", "volume_above",
           "auto_angular_step", "heading_step"]


NO_SCORE = -(1 << 62)  # below any objective: "no best yet"
SEEDED = NO_SCORE + 1  # _bnb's ``known[0]``: (known[1:]) is a candidate to score and prune against from the start
MAX_PENALTY = 1 << 40  # prior penalties are capped here (far beyond any score), so sums stay in int64
TWO_PASS_CANDIDATES = 200_000  # branch_and_bound: from this many candidates, collect leaves in a second pass
BOX_SIZE_RATIO = 1.2  # box_sizes: a square size within this factor of a larger one is rounded up to it


def _ceil_log2(n: int) -> int:
    return max(int(n) - 1, 0).bit_length()


@dataclass(frozen=True)
class SearchWindow:
    """The lattice of candidate poses around ``init`` (relative pose of query in reference)."""

    init: np.ndarray  # (3,) window centre
    resolution_m: float  # linear step
    linear_cells: int  # L: offsets -L..L cells in rows and columns
    angular_step_rad: float
    angular_steps: int  # K: headings init.theta + k * step, k = -K..K
    depth: int  # spatial levels of the branch and bound: top blocks of 2^(depth - 1) offsets
    angular_levels: int = 0  # top blocks of 2^angular_levels headings (0: headings one by one)
    max_range_m: float = 0.0  # farthest query point (bounds how far a heading change moves a point)
    # range classes of the query points, ascending upper ranges ending at max_range_m (empty: one
    # class at max_range_m); a heading change of s steps moves a point of class c by at most
    # _class_blur[c, s] cells
    range_classes: tuple[float, ...] = ()

    @property
    def class_ranges(self) -> np.ndarray:
        """(G,) upper range of each range class (the last is ``max_range_m``)."""
        return np.array(self.range_classes if self.range_classes else (self.max_range_m,), np.float64)

    def point_classes(self, query_points) -> np.ndarray:
        """(M,) range class of each query point: the first class whose upper range holds it."""
        pts = np.asarray(query_points, np.float64).reshape(-1, 2)
        rho = np.hypot(pts[:, 0], pts[:, 1])
        cls = np.searchsorted(self.class_ranges, rho, side="left")
        if len(cls) and cls.max() >= len(self.class_ranges):
            raise ValueError("point_classes: a query point lies beyond the window's max_range_m")
        return cls.astype(np.int64)

    @functools.cached_property
    def _class_blur(self) -> np.ndarray:
        s = np.arange((1 << self.angular_levels) + 1)
        chord = 2.0 * self.class_ranges[:, None] * np.sin(0.5 * s[None, :] * self.angular_step_rad)
        e = np.ceil(chord / self.resolution_m + 1e-9).astype(np.int64)  # same guard as angular_blur_cells
        e[:, 0] = 0
        return np.minimum(e, self._blur[None, :])

    @property
    def angles(self) -> np.ndarray:
        """(2K + 1,) heading offsets in radians."""
        return np.arange(-self.angular_steps, self.angular_steps + 1) * self.angular_step_rad

    @property
    def num_angles(self) -> int:
        return 2 * self.angular_steps + 1

    @property
    def num_offsets(self) -> int:
        return 2 * self.linear_cells + 1

    @property
    def num_candidates(self) -> int:
        return self.num_angles * self.num_offsets**2

    def angular_blur_cells(self) -> np.ndarray:
        """(2^angular_levels + 1,) E[s]: cells a point can move when the heading changes by s steps."""
        return self._blur.copy()

    @functools.cached_property
    def _blur(self) -> np.ndarray:
        s = np.arange((1 << self.angular_levels) + 1)
        chord = 2.0 * self.max_range_m * np.sin(0.5 * s * self.angular_step_rad)
        e = np.ceil(chord / self.resolution_m + 1e-9).astype(np.int64)  # + guard against rounding
        e[0] = 0
        return e

    @functools.cached_property
    def top_blur_cells(self) -> int:
        """E of a top node: its representative heading is at most 2^(a - 1) steps from the others."""
        if self.angular_levels == 0:
            return 0
        return int(self._blur[1 << (self.angular_levels - 1)])

    @functools.cached_property
    def pyramid_depth(self) -> int:
        """Levels of the max pyramid the branch and bound needs."""
        return _ceil_log2((1 << (self.depth - 1)) + 2 * self.top_blur_cells) + 1

    @functools.cached_property
    def box_sizes(self) -> tuple[int, ...]:
        """Square sizes to max-pool the table over for the branch and bound, descending.

        A node of ``2^a`` headings and ``2^h`` offsets bounds a point of range
        class c with a square of ``2^h + 2 E_c[2^(a - 1)]`` cells (``2^h`` at
        ``a = 0``); the split rule of ``_bnb`` (headings while their blur is at
        least half the offset block, else offsets) makes the (a, h) of the nodes
        one chain from the top to (0, 0). Each level costs a pass over the table,
        so a wanted size within ``BOX_SIZE_RATIO`` of a larger kept one is left
        out (the bound then uses that larger square: still a bound).
        """
        blur, cblur = self._blur, self._class_blur
        a, h = self.angular_levels, self.depth - 1
        want = {1}
        while True:
            for e in (cblur[:, 1 << (a - 1)] if a > 0 else [0]):
                want.add((1 << h) + 2 * int(e))
            if a == 0 and h == 0:
                break
            if a > 0 and (h == 0 or blur[1 << (a - 1)] * 2 >= (1 << h)):
                a -= 1
            else:
                h -= 1
        kept = []
        for n in sorted(want, reverse=True):
            if not kept or n == 1 or n * BOX_SIZE_RATIO < kept[-1]:
                kept.append(n)
        return tuple(kept)

    @property
    def pad_cells(self) -> int:
        """Margin the lookup table needs so that no lookup of either search leaves it."""
        return 2 * self.linear_cells + 2 * self.top_blur_cells + (1 << (self.pyramid_depth - 1)) + 1

    def pose(self, k: int, dr: int, dc: int) -> np.ndarray:
        """Relative pose of lattice index (k, dr, dc) (offsets, not shifted indices)."""
        return np.array([self.init[0] + dc * self.resolution_m, self.init[1] - dr * self.resolution_m,
                         self.init[2] + k * self.angular_step_rad])

    def index_of(self, pose) -> tuple[int, int, int] | None:
        """The shifted index (k, dr, dc) of the lattice node nearest ``pose`` (3,), None where it lies outside
        the window (the inverse of ``pose``, up to rounding)."""
        p = np.asarray(pose, np.float64).reshape(3)
        if not np.all(np.isfinite(p)):
            return None
        turn = math.remainder(p[2] - self.init[2], 2.0 * math.pi)
        k = round(turn / self.angular_step_rad) if self.angular_step_rad > 0 else 0
        dc = round((p[0] - self.init[0]) / self.resolution_m)
        dr = round((self.init[1] - p[1]) / self.resolution_m)
        lin = self.linear_cells
        if abs(k) > self.angular_steps or abs(dr) > lin or abs(dc) > lin:
            return None
        return k + self.angular_steps, dr + lin, dc + lin


@dataclass(frozen=True)
class ScorePrior:
    """A Gaussian prior on the pose as an integer penalty per lattice index, separable by axis.

    The objective of both searches is ``score - penalty`` with
    ``penalty(k, dr, dc) = heading[k] + rows[dr] + cols[dc]`` (shifted
    indices). Each array is a rounded quadratic, so it is non-increasing up to
    its first minimum and non-decreasing after it: the smallest penalty over a
    block of indices is at the block's point nearest that minimum, which is
    what keeps the branch and bound exact with a prior.
    """

    heading: np.ndarray  # (A,) int64
    rows: np.ndarray  # (2L + 1,) int64
    cols: np.ndarray  # (2L + 1,) int64

    def penalty(self, index) -> int:
        k, r, c = (int(i) for i in index)
        return int(self.heading[k] + self.rows[r] + self.cols[c])

    def volume(self) -> np.ndarray:
        """(A, 2L + 1, 2L + 1) int64 penalty of every candidate (the exhaustive search's)."""
        return self.heading[:, None, None] + self.rows[None, :, None] + self.cols[None, None, :]

    @staticmethod
    def none(window: SearchWindow) -> ScorePrior:
        z = np.zeros(window.num_offsets, np.int64)
        return ScorePrior(np.zeros(window.num_angles, np.int64), z, z.copy())


def _penalty(x: np.ndarray, mean: float, std: float, units_per_nat: float, outlier: float) -> np.ndarray:
    q = 0.5 * ((x - mean) / std) ** 2
    # -log((1 - w) exp(-q) + w): Gaussian near the mean, flat (at most -log w) far from it
    nats = q if outlier <= 0 else -np.logaddexp(np.log1p(-outlier) - q, np.log(outlier))
    return np.minimum(np.rint(units_per_nat * nats), MAX_PENALTY).astype(np.int64)


def score_prior(window: SearchWindow, mean, std_m: float, std_rad: float, points_per_nat: float,
                outlier: float = 0.0) -> ScorePrior:
    """The ``ScorePrior`` of a pose ~ N(mean, diag(std_m^2, std_m^2, std_rad^2)) on ``window``'s lattice.

    ``points_per_nat``: score points worth one nat of prior log-density (the
    matcher's likelihood is ``exp(beta_eff * score)``, so this is ``1 / beta_eff``).
    ``outlier``: per axis, the prior is ``(1 - outlier) N + outlier`` (a flat
    floor), so that a wheel slip far beyond the noise model costs at most
    ``-log(outlier)`` nats per axis instead of overruling the scan.
    Translation noise is isotropic, so the penalty does not depend on the frame
    the mean's translation is expressed in. The mean heading is taken at its
    turn nearest the window's centre and headings are not wrapped after that, so
    the heading penalty stays unimodal over any window (wrapping each heading
    would give two minima in a window reaching half a turn from the mean).
    """
    mean = np.asarray(mean, np.float64).reshape(3)
    if not (np.all(np.isfinite(mean)) and std_m > 0 and std_rad > 0 and points_per_nat > 0 and 0 <= outlier < 1):
        raise ValueError(f"score_prior: need a finite mean and positive deviations, got mean {mean}, "
                         f"std_m {std_m}, std_rad {std_rad}, points_per_nat {points_per_nat}, outlier {outlier}")
    units = points_per_nat * QMAX
    off = np.arange(-window.linear_cells, window.linear_cells + 1) * window.resolution_m
    dth = window.angles - float(se2.wrap_angle(mean[2] - window.init[2]))
    return ScorePrior(_penalty(dth, 0.0, std_rad, units, outlier),
                      _penalty(window.init[1] - off, mean[1], std_m, units, outlier),  # row dr: y = init.y - dr * res
                      _penalty(window.init[0] + off, mean[0], std_m, units, outlier))


def auto_angular_step(resolution_m: float, max_range_m: float) -> float:
    """Heading step (rad) that moves a point at ``max_range_m`` by one cell (Hess et al., eq. 7)."""
    d = max(float(max_range_m), resolution_m)
    # a hair under the exact step, so that s steps move that point by a hair under s cells and the
    # branch and bound's heading blur (a ceiling with a guard against rounding) is s, not s + 1
    return float(np.arccos(1.0 - resolution_m**2 / (2.0 * d * d))) * (1.0 - 1e-6)


def heading_step(query_points, resolution_m: float, angular_step_deg: float = 0.0) -> float:
    """The heading step (rad) ``search_window`` uses for a query (M, 2) (0: auto, from its farthest point)."""
    pts = np.asarray(query_points, np.float64).reshape(-1, 2)
    far = float(np.hypot(pts[:, 0], pts[:, 1]).max()) if len(pts) else 0.0  # as search_window
    return _heading_step(far, resolution_m, angular_step_deg)


def _heading_step(far: float, resolution_m: float, angular_step_deg: float) -> float:
    if angular_step_deg > 0:
        return float(np.radians(angular_step_deg))
    return auto_angular_step(resolution_m, far if far > 0 else 1.0)


def search_window(query_points, resolution_m: float, linear_window_m: float, angular_window_deg: float,
                  angular_step_deg: float = 0.0, init=None, depth: int = 0,
                  angular_levels: int = -1) -> SearchWindow:
    """Search parameters for a query (M, 2); ``angular_step_deg`` 0, ``depth`` 0, ``angular_levels`` -1: auto."""
    init = np.zeros(3) if init is None else np.asarray(init, np.float64).reshape(3)
    pts = np.asarray(query_points, np.float64).reshape(-1, 2)
    rho = np.hypot(pts[:, 0], pts[:, 1])  # as point_classes: the farthest point is in the last class
    far = float(rho.max()) if len(rho) else 0.0
    step = _heading_step(far, resolution_m, angular_step_deg)
    window = np.radians(angular_window_deg)
    k = int(np.ceil(window / step - 1e-9)) if window > 0 else 0
    lin = int(np.ceil(linear_window_m / resolution_m - 1e-9))
    if depth <= 0:
        # top blocks of about half the window (a few top nodes per heading), at most 32 cells:
        # coarser bounds are too loose to prune (measured on freiburg-079)
        depth = 1
        while (1 << (depth - 1)) < (2 * lin + 1 + 1) // 2 and depth < 6:
            depth += 1
    if angular_levels < 0:
        # heading blocks whose blur E stays within half the top spatial block: the top bound then uses
        # the next pyramid level, and headings and offsets are split in step (auto step: E ~ 2^(a - 1))
        half = max((1 << (depth - 1)) // 2, 1)
        a = 0
        while (1 << (a + 1)) <= 2 * k + 1 and _blur_cells(far, (1 << a) * step, resolution_m) <= half:
            a += 1
        angular_levels = a
    return SearchWindow(init, float(resolution_m), lin, float(step), k, int(depth), int(angular_levels), far,
                        _range_classes(rho, far))


def _blur_cells(rho: float, angle: float, resolution_m: float) -> int:
    """Cells a point at range ``rho`` moves when the heading changes by ``angle`` (``SearchWindow._blur``)."""
    return int(np.ceil(2.0 * rho * np.sin(0.5 * angle) / resolution_m + 1e-9)) if angle > 0 else 0


RANGE_QUANTILES = (0.5, 0.75, 0.9)  # range classes: most points are much nearer than the farthest one


def _range_classes(rho: np.ndarray, far: float) -> tuple[float, ...]:
    """Upper ranges of the query's range classes: a few quantiles of the point ranges, then ``far``.

    The quantiles are numpy's default (linear) ones, computed on one sort (``np.quantile`` costs
    more than the rest of the window set-up).
    """
    if len(rho) == 0 or far <= 0:
        return ()
    r = np.sort(rho)
    pos = np.array(RANGE_QUANTILES) * (len(r) - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, len(r) - 1)
    q = r[lo] + (pos - lo) * (r[hi] - r[lo])
    return tuple(sorted({float(x) for x in q if x < far})) + (far,)


@dataclass(frozen=True)
class QueryCells:
    """The query cut to table cells, per heading ``k`` (A headings, at most M entries each).

    Entry ``j < counts[k]`` of heading ``k`` is the table cell with flat index
    ``flat[k, j] = row * width + col`` and multiplicity ``weights[k, j]``:
    consecutive points of the scan falling into the same cell are merged
    (exact: the score is a sum), which saves work where beams are denser than
    the cells. Entries at ``j >= counts[k]`` are unused (not initialised).
    """

    flat: np.ndarray  # (A, M) int32
    weights: np.ndarray  # (A, M) int32
    counts: np.ndarray  # (A,) int64
    width: int  # table columns

    @property
    def num_entries(self) -> int:
        return int(self.counts.sum())

    @property
    def num_points(self) -> np.ndarray:
        """(A,) query points per heading that can reach the reference."""
        return np.array([int(self.weights[k, : self.counts[k]].sum()) for k in range(len(self.counts))])

    def cells(self, k: int) -> np.ndarray:
        """(counts[k], 2) (row, col) of heading ``k``'s entries."""
        f = self.flat[k, : self.counts[k]].astype(np.int64)
        return np.stack([f // self.width, f % self.width], axis=1)


@nb.njit(cache=True, nogil=True)
def _heading_map(angles, init, affine):
    """(A, 6): per heading, (row, col) = (rx x + ry y + r0, cx x + cy y + c0) of a query point (x, y)."""
    out = np.empty((angles.shape[0], 6))
    for k in range(angles.shape[0]):
        th = init[2] + angles[k]
        c, s = np.cos(th), np.sin(th)
        # affine @ (R(th) p + init.xy)
        out[k, 0] = affine[0, 0] * c + affine[0, 1] * s
        out[k, 1] = -affine[0, 0] * s + affine[0, 1] * c
        out[k, 2] = affine[0, 0] * init[0] + affine[0, 1] * init[1] + affine[0, 2]
        out[k, 3] = affine[1, 0] * c + affine[1, 1] * s
        out[k, 4] = -affine[1, 0] * s + affine[1, 1] * c
        out[k, 5] = affine[1, 0] * init[0] + affine[1, 1] * init[1] + affine[1, 2]
    return out


@nb.njit(cache=True, inline="always")
def _cells_of_heading(k, px, py, hmap, lo_r, hi_r, lo_c, hi_c, ur, uc):
    """Pass 1 of a heading cut (branch-free, SIMD): table cells of every point, -1 rows outside the bounds."""
    rx, ry, r0, cx, cy, c0 = hmap[k, 0], hmap[k, 1], hmap[k, 2], hmap[k, 3], hmap[k, 4], hmap[k, 5]
    for j in range(px.shape[0]):
        u = rx * px[j] + ry * py[j] + r0
        v = cx * px[j] + cy * py[j] + c0
        inside = (u >= lo_r) & (u < hi_r) & (v >= lo_c) & (v < hi_c)
        # lo >= 0, so inside the bounds truncation is floor
        ur[j] = np.int32(u) if inside else -1
        uc[j] = np.int32(v)


@nb.njit(cache=True, nogil=True)
def _cut_heading(k, px, py, pcls, hmap, lo_r, hi_r, lo_c, hi_c, width, flat, wts, ecls, ur, uc):
    """Cells of heading ``k`` into ``flat[k]``, ``wts[k]``; returns the entry count.

    With range classes (``pcls`` of the points, not empty) each entry also keeps its class in
    ``ecls[k]``: the largest of its merged points (the branch and bound's blur); without, ``ecls``
    is not touched.
    """
    _cells_of_heading(k, px, py, hmap, lo_r, hi_r, lo_c, hi_c, ur, uc)
    keep_cls = pcls.shape[0] > 0
    # pass 2: keep the inside ones, merging runs of consecutive points in one cell
    n = 0
    last = -1
    for j in range(px.shape[0]):
        if ur[j] < 0:
            continue
        f = ur[j] * width + uc[j]
        if f == last:
            wts[k, n - 1] += 1
            if keep_cls and pcls[j] > ecls[k, n - 1]:
                ecls[k, n - 1] = pcls[j]
        else:
            flat[k, n] = f
            wts[k, n] = 1
            if keep_cls:
                ecls[k, n] = pcls[j]
            n += 1
            last = f
    return n


@nb.njit(cache=True, nogil=True)
def _discretize(px, py, hmap, lo_r, hi_r, lo_c, hi_c, width):
    a_n, m = hmap.shape[0], px.shape[0]
    flat = np.empty((a_n, m), np.int32)
    wts = np.empty((a_n, m), np.int32)
    counts = np.zeros(a_n, np.int64)
    ur = np.empty(m, np.int32)
    uc = np.empty(m, np.int32)
    no_cls = np.empty(0, np.int64)  # no range classes
    no_ecls = np.empty((0, 0), np.int32)
    for k in range(a_n):
        counts[k] = _cut_heading(k, px, py, no_cls, hmap, lo_r, hi_r, lo_c, hi_c, width, flat, wts, no_ecls,
                                 ur, uc)
    return flat, wts, counts


def _keep_bounds(field: LikelihoodField, reach: int):
    """Table-coordinate bounds of the points kept: those within ``reach`` cells of the blurred reference."""
    h, w = field.table.shape
    lo = field.pad_cells - reach
    if lo < 0:
        raise ValueError(f"discretize: the field's pad ({field.pad_cells}) is smaller than the reach ({reach})")
    if h * w >= 2**31:
        raise ValueError(f"discretize: table of {h} x {w} cells is too large for int32 cell indices")
    return lo, h - lo, lo, w - lo


def _xy(query_points):
    pts = np.asarray(query_points, np.float64).reshape(-1, 2)
    return np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])


def discretize(query_points, window: SearchWindow, field: LikelihoodField) -> QueryCells:
    """The query (M, 2) rotated by every heading of ``window``, moved by ``init.xy``, cut to cells."""
    px, py = _xy(query_points)
    hmap = _heading_map(window.angles, np.asarray(window.init, np.float64), field.affine)
    w = field.table.shape[1]
    flat, wts, counts = _discretize(px, py, hmap, *_keep_bounds(field, window.linear_cells), w)
    return QueryCells(flat, wts, counts, int(w))


@nb.njit(parallel=True, cache=True, nogil=True)
def _exhaustive(table, flat, wts, counts, lin):
    a_n = flat.shape[0]
    width = table.shape[1]
    n = 2 * lin + 1
    vol = np.zeros((a_n, n, n), np.int32)
    for k in nb.prange(a_n):
        acc = vol[k]
        for j in range(counts[k]):
            r0 = flat[k, j] // width - lin
            c0 = flat[k, j] % width - lin
            wj = wts[k, j]
            for dr in range(n):
                trow = table[r0 + dr, c0:c0 + n]
                arow = acc[dr]
                if wj == 1:
                    for dc in range(n):
                        arow[dc] += trow[dc]
                else:
                    for dc in range(n):
                        arow[dc] += wj * trow[dc]
    return vol


def exhaustive_scores(field: LikelihoodField, cells: QueryCells, window: SearchWindow) -> np.ndarray:
    """Every candidate's score: (A, 2L + 1, 2L + 1) int32, index (k + K, dr + L, dc + L)."""
    if cells.width != field.table.shape[1]:
        raise ValueError("exhaustive_scores: cells were cut for another table")
    work = int(cells.counts.sum()) * (2 * window.linear_cells + 1) ** 2  # table cells added
    kernel = _exhaustive if work >= SERIAL_WORK_LIMIT else _exhaustive_serial
    return kernel(field.table, cells.flat, cells.weights, cells.counts, window.linear_cells)


# below this many cell additions (~2 ms of one core) the exhaustive search runs on one thread: a
# parallel region costs a thread wake-up, and on a loaded machine a descheduled worker stalls it by
# a whole time slice, far longer than the hybrid's few-thousand-candidate windows take to score
SERIAL_WORK_LIMIT = 4_000_000


@nb.njit(cache=True, nogil=True)
def _exhaustive_serial(table, flat, wts, counts, lin):
    """``_exhaustive`` on one thread (same sums, same order per heading)."""
    a_n = flat.shape[0]
    width = table.shape[1]
    n = 2 * lin + 1
    vol = np.zeros((a_n, n, n), np.int32)
    for k in range(a_n):
        acc = vol[k]
        for j in range(counts[k]):
            r0 = flat[k, j] // width - lin
            c0 = flat[k, j] % width - lin
            wj = wts[k, j]
            for dr in range(n):
                trow = table[r0 + dr, c0:c0 + n]
                arow = acc[dr]
                for dc in range(n):
                    arow[dc] += wj * trow[dc]
    return vol


def best_of_volume(vol: np.ndarray) -> tuple[int, tuple[int, int, int]]:
    """Best score and its (k, dr, dc) indices (shifted, >= 0); ties to the first in C order."""
    flat = int(np.argmax(vol))  # argmax returns the first maximum: the lexicographic tie-break
    idx = np.unravel_index(flat, vol.shape)
    return int(vol.reshape(-1)[flat]), (int(idx[0]), int(idx[1]), int(idx[2]))


@nb.njit(cache=True, inline="always")
def _less(k0, r0, c0, k1, r1, c1):
    """Lexicographic (k0, r0, c0) < (k1, r1, c1)."""
    if k0 != k1:
        return k0 < k1
    if r0 != r1:
        return r0 < r1
    return c0 < c1


@nb.njit(cache=True, inline="always")
def _ceil_log2_nb(n):
    g = 0
    while (1 << g) < n:
        g += 1
    return g


@nb.njit(cache=True, inline="always")
def _least(pen, first_min, lo, hi):
    """Smallest of the unimodal ``pen`` over ``[lo, hi]`` (``ScorePrior``)."""
    if first_min < lo:
        return pen[lo]
    if first_min > hi:
        return pen[hi]
    return pen[first_min]


# One kernel on purpose: cut into bound / push / leaf functions with the state passed between them, the
# same search ran markedly slower (the bound is the inner loop; the architecture issue's note has figures).
@nb.njit(cache=True, nogil=True)
def _bnb(levels, size_lev, width, px, py, pcls, hmap, bounds, lin, a_top, h_top, blur, cblur, pen_k, pen_r, pen_c,
         margin, cap, known):
    """Best-first depth-first branch and bound over (heading block, offset block) nodes.

    With ``margin >= 0`` a node also survives while its bound is >= best - margin,
    and leaves scoring >= best - margin are kept (up to ``cap``; then
    ``complete`` is False and the search goes on as a plain one). The best is
    exact either way.
    """
    a_n = hmap.shape[0]
    m = px.shape[0]
    lo_r, hi_r, lo_c, hi_c = bounds[0], bounds[1], bounds[2], bounds[3]
    n_cls = cblur.shape[0]
    hw = levels.shape[1]
    lv = levels.reshape(levels.shape[0] * hw)
    flat = np.empty((a_n, m), np.int32)
    wts = np.empty((a_n, m), np.int32)
    ecls = np.empty((a_n, m), np.int32)
    counts = np.full(a_n, -1, np.int64)  # -1: heading not cut yet
    ur = np.empty(m, np.int32)
    uc = np.empty(m, np.int32)
    base = np.empty(n_cls, np.int64)
    evaluated = 0
    min_k, min_r, min_c = np.argmin(pen_k), np.argmin(pen_r), np.argmin(pen_c)

    def bound(k0, a, h, r0, c0):
        # representative heading and span of the block [k0, k0 + 2^a) (clipped to the window)
        if a == 0:
            kc, d = k0, 0
        else:
            kend = min(k0 + (1 << a), a_n) - 1
            kc = min(k0 + (1 << (a - 1)), kend)
            d = max(kc - k0, kend - kc)
        if counts[kc] < 0:
            counts[kc] = _cut_heading(kc, px, py, pcls, hmap, lo_r, hi_r, lo_c, hi_c, width, flat, wts, ecls,
                                      ur, uc)
        # per range class c: its blur E_c, and the smallest square of at least 2^h + 2 E_c cells
        for c in range(n_cls):
            e = cblur[c, d]
            base[c] = size_lev[(1 << h) + 2 * e] * hw + (r0 - e) * width + (c0 - e)
        # the prior's smallest penalty over the node's block (shifted indices)
        s = -(_least(pen_k, min_k, k0, min(k0 + (1 << a), a_n) - 1)
              + _least(pen_r, min_r, r0 + lin, min(r0 + (1 << h) - 1, lin) + lin)
              + _least(pen_c, min_c, c0 + lin, min(c0 + (1 << h) - 1, lin) + lin))
        if n_cls == 1 or d == 0:
            off = base[0]
            for j in range(counts[kc]):
                s += wts[kc, j] * lv[flat[kc, j] + off]
        else:
            for j in range(counts[kc]):
                s += wts[kc, j] * lv[flat[kc, j] + base[ecls[kc, j]]]
        return s

    s_top = 1 << h_top
    b_top = 1 << a_top
    n_ang = (a_n + b_top - 1) // b_top
    n_off = (2 * lin + 1 + s_top - 1) // s_top
    n_top = n_ang * n_off * n_off
    top = np.empty(n_top, np.int64)
    for q in range(n_top):
        ka, i, j = q // (n_off * n_off), (q // n_off) % n_off, q % n_off
        top[q] = bound(ka * b_top, a_top, h_top, -lin + i * s_top, -lin + j * s_top)
    evaluated += n_top
    # ascending score, and among equal scores descending index: the stack then pops the best score
    # with the smallest index first (any order gives the same answer; this one prunes ties sooner)
    key = np.empty(n_top, np.int64)
    for q in range(n_top):
        key[q] = top[q] * n_top + (n_top - 1 - q)
    order = np.argsort(key)
    scap = n_top + 4 * (a_top + h_top) + 8
    st_k = np.empty(scap, np.int64)
    st_a = np.empty(scap, np.int64)
    st_h = np.empty(scap, np.int64)
    st_r = np.empty(scap, np.int64)
    st_c = np.empty(scap, np.int64)
    st_s = np.empty(scap, np.int64)
    sp = 0
    for q in range(n_top):
        f = order[q]
        st_k[sp] = (f // (n_off * n_off)) * b_top
        st_a[sp] = a_top
        st_h[sp] = h_top
        st_r[sp] = -lin + ((f // n_off) % n_off) * s_top
        st_c[sp] = -lin + (f % n_off) * s_top
        st_s[sp] = top[f]
        sp += 1
    collect = margin >= 0
    complete = True
    out = np.empty((cap if collect else 0, 4), np.int64)
    n_out = 0
    best = NO_SCORE
    bk, br, bc = 0, 0, 0
    if known[0] == SEEDED:  # a candidate (a guess): its exact score is the running best from the start
        best, bk, br, bc = bound(known[1], 0, 0, known[2], known[3]), known[1], known[2], known[3]
        evaluated += 1
    elif known[0] > NO_SCORE:  # the optimum from an earlier search: prune against it from the start
        best, bk, br, bc = known[0], known[1], known[2], known[3]
    ch_s = np.empty(4, np.int64)
    ch_k = np.empty(4, np.int64)
    ch_r = np.empty(4, np.int64)
    ch_c = np.empty(4, np.int64)
    while sp > 0:
        sp -= 1
        k0, a, h, r0, c0, sc = st_k[sp], st_a[sp], st_h[sp], st_r[sp], st_c[sp], st_s[sp]
        better = sc > best or (sc == best and _less(k0, r0, c0, bk, br, bc))
        if not better and not (collect and sc >= best - margin):
            continue
        if a == 0 and h == 0:
            if collect and sc >= best - margin:
                if n_out == cap:  # full: drop what fell below the cut since, then give up if still full
                    keep = 0
                    for q in range(n_out):
                        if out[q, 3] >= max(best, sc) - margin:
                            out[keep] = out[q]
                            keep += 1
                    n_out = keep
                    if n_out == cap:
                        collect = False
                        complete = False
                if collect:
                    out[n_out, 0] = k0
                    out[n_out, 1] = r0
                    out[n_out, 2] = c0
                    out[n_out, 3] = sc
                    n_out += 1
            if better:
                best, bk, br, bc = sc, k0, r0, c0
            continue
        # split headings while they blur more than half the offset block, else split offsets
        split_heading = a > 0 and (h == 0 or blur[1 << (a - 1)] * 2 >= (1 << h))
        nc = 0
        if split_heading:
            half = 1 << (a - 1)
            for t in range(2):
                kk = k0 + t * half
                if kk >= a_n:
                    continue
                ch_k[nc], ch_r[nc], ch_c[nc] = kk, r0, c0
                ch_s[nc] = bound(kk, a - 1, h, r0, c0)
                nc += 1
            na, nh = a - 1, h
        else:
            half = 1 << (h - 1)
            for t in range(4):
                rr = r0 + (t // 2) * half
                cc = c0 + (t % 2) * half
                if rr > lin or cc > lin:
                    continue
                ch_k[nc], ch_r[nc], ch_c[nc] = k0, rr, cc
                ch_s[nc] = bound(k0, a, h - 1, rr, cc)
                nc += 1
            na, nh = a, h - 1
        evaluated += nc
        # insertion sort, ascending; equal scores: the larger index is pushed first, popped later
        for p in range(1, nc):
            vs, vk, vr, vc = ch_s[p], ch_k[p], ch_r[p], ch_c[p]
            q = p
            while q > 0 and ch_s[q - 1] >= vs:
                ch_s[q], ch_k[q], ch_r[q], ch_c[q] = ch_s[q - 1], ch_k[q - 1], ch_r[q - 1], ch_c[q - 1]
                q -= 1
            ch_s[q], ch_k[q], ch_r[q], ch_c[q] = vs, vk, vr, vc
        for p in range(nc):
            st_k[sp], st_a[sp], st_h[sp], st_r[sp], st_c[sp], st_s[sp] = ch_k[p], na, nh, ch_r[p], ch_c[p], ch_s[p]
            sp += 1
    keep = 0
    for q in range(n_out):  # the leaves within the margin of the final best
        if out[q, 3] >= best - margin:
            out[keep] = out[q]
            keep += 1
    return best, bk, br, bc, evaluated, out[:keep], complete


@dataclass(frozen=True)
class BoxMax:
    """Max-pooled copies of a field's table for the branch and bound, one per square size.

    ``levels[i, r, c]`` is the max of the table over ``[r, r + sizes[i]) x [c, c + sizes[i])``.
    ``max_pyramid`` is the special case ``sizes = 2^h``; ``box_max`` builds the
    sizes ``window.box_sizes`` the nodes need, so that a node's bound looks up
    squares of ``2^h + 2E`` cells rather than the next power of two (tighter
    bounds, fewer nodes; the optimum and the leaves are the same).
    """

    levels: np.ndarray  # (L, H, W)
    sizes: np.ndarray  # (L,) int64, ascending, sizes[0] == 1


def box_max(field: LikelihoodField, window: SearchWindow, reuse: bool = False) -> BoxMax:
    """The ``BoxMax`` of ``field``'s table with the square sizes ``window``'s branch and bound needs.

    ``reuse``: in a per-thread buffer that the next ``reuse`` call overwrites (``lookup.box_max_levels``).
    """
    levels, sizes = box_max_levels(field.table, window.box_sizes, reuse)
    return BoxMax(levels, sizes)


def branch_and_bound(pyr, query_points, window: SearchWindow, field: LikelihoodField,
                     margin: int = -1, cap: int = 0, two_pass: bool | None = None, prior: ScorePrior | None = None,
                     seed=None):
    """Exact best candidate by branch and bound over max-pooled copies of ``field``'s table.

    ``pyr`` is ``box_max(field, window)`` or ``max_pyramid(field.table,
    window.pyramid_depth)`` (same answer, looser bounds). Returns (best
    score, (k, dr, dc) shifted indices like ``best_of_volume``, number of node
    bounds computed, leaves, complete). With ``margin >= 0`` the same search also
    returns every candidate scoring ``>= best - margin`` as rows (k, dr, dc,
    score) (shifted indices, unsorted; at most ``cap``, else ``complete`` is
    False), the input of the covariance. With a ``prior`` the objective is the score minus the
    prior's penalty, in the best, the leaves and the bounds alike.

    ``seed``: a candidate (k, dr, dc) (shifted indices) believed good, e.g. another
    matcher's answer: its exact score is the best from the start, so nodes below
    it are pruned before any leaf is reached. The answer is the same with or
    without it (the best score, the smallest index among equals); only the work
    falls, by how close the seed's score is to the optimum's.
    """
    if isinstance(pyr, BoxMax):
        levels, sizes = pyr.levels, np.asarray(pyr.sizes, np.int64)
    else:
        levels = pyr
        if levels.shape[0] != window.pyramid_depth:
            raise ValueError(f"branch_and_bound: pyramid depth {levels.shape[0]} != window.pyramid_depth "
                             f"{window.pyramid_depth}")
        sizes = np.array([1 << g for g in range(levels.shape[0])], np.int64)
    depth, h, w = levels.shape
    if (h, w) != field.table.shape:
        raise ValueError("branch_and_bound: the pyramid is not of this field's table")
    need = (1 << (window.depth - 1)) + 2 * window.top_blur_cells  # the largest square a node needs
    if len(sizes) != depth or sizes[0] != 1 or sizes[-1] < need:
        raise ValueError(f"branch_and_bound: squares {sizes.tolist()} do not reach the {need} cells needed")
    size_lev = np.searchsorted(sizes, np.arange(need + 1)).astype(np.int64)
    px, py = _xy(query_points)
    pcls = window.point_classes(query_points)
    hmap = _heading_map(window.angles, np.asarray(window.init, np.float64), field.affine)
    bounds = np.array(_keep_bounds(field, window.linear_cells + window.top_blur_cells), np.int64)
    args = (levels.reshape(depth, h * w), size_lev, w, px, py, pcls, hmap, bounds, window.linear_cells,
            window.angular_levels, window.depth - 1, window._blur, window._class_blur,
            *_prior_arrays(prior, window))
    known = np.full(4, -1, np.int64)
    known[0] = NO_SCORE
    if seed is not None:
        k, r, c = (int(v) for v in seed)
        lin = window.linear_cells
        if not (0 <= k < window.num_angles and 0 <= r <= 2 * lin and 0 <= c <= 2 * lin):
            raise ValueError(f"branch_and_bound: seed {tuple(seed)} lies outside the window's "
                             f"{window.num_angles} x {2 * lin + 1} x {2 * lin + 1} candidates")
        known[:] = (SEEDED, k, r - lin, c - lin)
    ev0 = 0
    if two_pass is None:  # measured on freiburg-079: two passes pay from a few 1e5 candidates on
        two_pass = window.num_candidates >= TWO_PASS_CANDIDATES
    if margin >= 0 and two_pass:
        # first the plain search (tight pruning against a running best), then the collecting one
        # against the known optimum: a lower bound known from the start prunes far better
        best, k, r, c, ev0, _, _ = _bnb(*args, -1, 1, known)
        known[:] = (best, k, r, c)
    best, k, r, c, ev, leaves, complete = _bnb(*args, int(margin), max(int(cap), 1), known)
    ev += ev0
    lin = window.linear_cells
    leaves = leaves.copy()
    leaves[:, 1:3] += lin
    return int(best), (int(k), int(r + lin), int(c + lin)), int(ev), leaves, bool(complete)


def _prior_arrays(prior: ScorePrior | None, window: SearchWindow):
    p = prior if prior is not None else ScorePrior.none(window)
    if (len(p.heading), len(p.rows), len(p.cols)) != (window.num_angles, window.num_offsets, window.num_offsets):
        raise ValueError("branch_and_bound: the prior was made for another window")
    return (np.ascontiguousarray(p.heading, np.int64), np.ascontiguousarray(p.rows, np.int64),
            np.ascontiguousarray(p.cols, np.int64))


def volume_above(vol: np.ndarray, threshold: int, cap: int):
    """Candidates scoring ``>= threshold`` in an exhaustive volume: (n, 4) rows (k, dr, dc, score), complete."""
    idx = np.argwhere(vol >= threshold)
    if len(idx) > cap:
        return np.zeros((0, 4), np.int64), False
    out = np.empty((len(idx), 4), np.int64)
    out[:, :3] = idx
    out[:, 3] = vol[idx[:, 0], idx[:, 1], idx[:, 2]]
    return out, True
