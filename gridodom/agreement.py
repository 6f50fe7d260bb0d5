"""How well two scans agree under a relative pose: the share of their points the other scan confirms.

A check of an estimate, not a matcher: nothing here searches. The network's
keyframe search (``gridodom.odometer.NetworkEstimator``) asks it which of
several answers the scans themselves support. Only points the other scan
could have seen count (inside its field of view and its farthest return), so
that a scanner of 180 deg driving a metre forwards is not punished for the
wall behind it that only the first scan saw.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from gridodom import se2
from gridodom.errors import ValidationError

__all__ = ["AGREE_M", "scan_agreement", "field_of_view"]

AGREE_M = 0.2  # a point is confirmed when the other scan has a point within this many metres


def field_of_view(angles) -> tuple[float, float]:
    """(start, width) rad of the arc a scan's beams cover: the complement of the widest gap between beams.

    Works whatever the angle convention ([-pi, pi), [0, 2 pi), any centre offset).
    """
    a = np.sort(np.mod(np.asarray(angles, np.float64)[np.isfinite(angles)], 2 * np.pi))
    if len(a) < 2:
        return 0.0, 0.0
    gaps = np.diff(np.append(a, a[0] + 2 * np.pi))
    g = int(np.argmax(gaps))
    return float(a[(g + 1) % len(a)]), float(2 * np.pi - gaps[g])


def scan_agreement(ranges0, angles0, ranges1, angles1, poses, tol_m: float = AGREE_M) -> np.ndarray:
    """(K, M) share of the visible points of both scans of M pairs confirmed under K candidate poses each.

    ``ranges*`` / ``angles*``: (M, B) (NaN: no return or padding); ``poses``:
    (K, M, 3) candidate poses of scan 1 in scan 0's frame. Scan 1's points
    mapped into scan 0's frame, and scan 0's into scan 1's, that fall inside
    the other scan's field of view and farthest return are visible; a visible
    point is confirmed when the other scan has a point within ``tol_m``. 0
    where nothing is visible.
    """
    poses = np.asarray(poses, np.float64)
    m = len(ranges0)
    if poses.ndim != 3 or poses.shape[1:] != (m, 3) or len(ranges1) != m:
        raise ValidationError(f"scan_agreement: need (K, {m}, 3) poses for {m} pairs, got {poses.shape} "
                              f"for {len(ranges0)} / {len(ranges1)} scans")
    if not (math.isfinite(tol_m) and tol_m > 0):
        raise ValidationError(f"scan_agreement: tol_m must be finite and > 0, got {tol_m}")
    r0, a0 = np.asarray(ranges0, np.float64), np.asarray(angles0, np.float64)
    r1, a1 = np.asarray(ranges1, np.float64), np.asarray(angles1, np.float64)
    # the pairs in one compiled loop (a Python loop over pairs cost more than the checks themselves)
    return _agreement(*_beam_points(r0, a0), *_beam_points(r1, a1), np.ascontiguousarray(poses),
                      np.ascontiguousarray(se2.inverse(poses)), float(tol_m))


def _beam_points(ranges: np.ndarray, angles: np.ndarray):
    """Per beam (M, B): x, y in the scan's frame, its range, whether it is a return, and its angle in [0, 2 pi)
    (NaN: no beam)."""
    ok = np.isfinite(ranges) & np.isfinite(angles) & (ranges > 0)
    with np.errstate(invalid="ignore"):
        x, y = ranges * np.cos(angles), ranges * np.sin(angles)
        wrapped = np.mod(angles, 2 * np.pi)
    return tuple(np.ascontiguousarray(v) for v in (x, y, ranges, ok, wrapped))


@numba.njit(cache=True, nogil=True)
def _agreement(x0, y0, r0, ok0, m0, x1, y1, r1, ok1, m1, poses, inverse, tol):
    """``scan_agreement`` of M pairs given ``_beam_points`` of both scans: (K, M)."""
    out = np.zeros((poses.shape[0], poses.shape[1]))
    for j in range(poses.shape[1]):
        p0, far0 = _returns(x0[j], y0[j], r0[j], ok0[j])
        p1, far1 = _returns(x1[j], y1[j], r1[j], ok1[j])
        if len(p0) == 0 or len(p1) == 0:
            continue
        s0, w0 = _arc(m0[j])
        s1, w1 = _arc(m1[j])
        o0, st0, cx0, cy0, ny0 = _cells(p0, tol)
        o1, st1, cx1, cy1, ny1 = _cells(p1, tol)
        # scan 1 in scan 0's frame checked against scan 0, and scan 0 in scan 1's frame against scan 1
        c1, v1 = _confirmed(p0, o0, st0, cx0, cy0, ny0, tol, p1, np.ascontiguousarray(poses[:, j]), s0, w0, far0)
        c0, v0 = _confirmed(p1, o1, st1, cx1, cy1, ny1, tol, p0, np.ascontiguousarray(inverse[:, j]), s1, w1, far1)
        for k in range(poses.shape[0]):
            seen = v1[k] + v0[k]
            if seen > 0:
                out[k, j] = (c1[k] + c0[k]) / seen
    return out


@numba.njit(cache=True, inline="always")
def _returns(x, y, r, ok):
    """The returns' points (N, 2) of one scan and its farthest range (0 with none)."""
    n = 0
    for i in range(len(ok)):
        n += ok[i]
    p = np.empty((n, 2))
    far = 0.0
    k = 0
    for i in range(len(ok)):
        if ok[i]:
            p[k, 0], p[k, 1] = x[i], y[i]
            far = max(far, r[i])
            k += 1
    return p, far


@numba.njit(cache=True, inline="always")
def _arc(wrapped):
    """``field_of_view`` of one scan's beam angles already in [0, 2 pi) (NaN: no beam)."""
    n = 0
    for v in wrapped:
        n += not math.isnan(v)
    if n < 2:
        return 0.0, 0.0
    a = np.empty(n)
    k = 0
    for v in wrapped:
        if not math.isnan(v):
            a[k] = v
            k += 1
    a = np.sort(a)
    g, widest = 0, -1.0
    for i in range(n):
        gap = (a[i + 1] if i + 1 < n else a[0] + 2 * np.pi) - a[i]
        if gap > widest:
            g, widest = i, gap
    return a[(g + 1) % n], 2 * np.pi - widest


@numba.njit(cache=True)
def _cells(points, cell):
    """Points (N, 2) sorted into square cells of ``cell`` metres: (order, starts, x0, y0, ny); cell k's points
    are ``order[starts[k]:starts[k + 1]]``, k = ix * ny + iy from the lower-left corner (x0, y0)."""
    n = len(points)
    x0, y0 = points[:, 0].min(), points[:, 1].min()
    nx = int((points[:, 0].max() - x0) / cell) + 1
    ny = int((points[:, 1].max() - y0) / cell) + 1
    key = np.empty(n, np.int64)
    starts = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        key[i] = int((points[i, 0] - x0) / cell) * ny + int((points[i, 1] - y0) / cell)
        starts[key[i] + 1] += 1
    starts = np.cumsum(starts)
    fill = starts[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[key[i]]] = i
        fill[key[i]] += 1
    return order, starts, x0, y0, ny


@numba.njit(cache=True)
def _confirmed(ref, order, starts, x0, y0, ny, tol, qry, poses, fov_start, fov_width, far):
    """For each of K poses (K, 3): how many points of ``qry`` mapped by it into ``ref``'s frame are visible
    (bearing within ``ref``'s field of view, ``fov_start`` + [0, ``fov_width``], and range within its farthest
    return ``far``) and how many of those have a point of ``ref`` closer than ``tol`` (its cells, ``_cells``, of
    ``tol`` metres: the 3 x 3 around a point hold every neighbour that close). (K,) and (K,) counts."""
    nx = (len(starts) - 1) // ny
    conf = np.zeros(len(poses), np.int64)
    vis = np.zeros(len(poses), np.int64)
    two_pi = 2.0 * np.pi
    for k in range(len(poses)):
        c, s = math.cos(poses[k, 2]), math.sin(poses[k, 2])
        for i in range(len(qry)):
            x = c * qry[i, 0] - s * qry[i, 1] + poses[k, 0]
            y = s * qry[i, 0] + c * qry[i, 1] + poses[k, 1]
            if not ((math.atan2(y, x) - fov_start) % two_pi <= fov_width and math.hypot(x, y) <= far):
                continue
            vis[k] += 1
            ix, iy = int(math.floor((x - x0) / tol)), int(math.floor((y - y0) / tol))
            found = False
            for cx in range(max(ix - 1, 0), min(ix + 2, nx)):
                for cy in range(max(iy - 1, 0), min(iy + 2, ny)):
                    cell = cx * ny + cy
                    for t in range(starts[cell], starts[cell + 1]):
                        j = order[t]
                        dx, dy = ref[j, 0] - x, ref[j, 1] - y
                        if dx * dx + dy * dy < tol * tol:
                            found = True
                            break
                    if found:
                        break
                if found:
                    break
            conf[k] += found
    return conf, vis
