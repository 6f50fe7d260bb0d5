"""Exact 2D ray casting against line segments and circles, in numba.

The world is static line segments ``(x0, y0, x1, y1)`` and circles
``(cx, cy, r)``, plus a few moving circles per scan (people). A beam from the
sensor at ``(x, y)`` with direction ``theta + angle`` returns the distance to
the first surface it meets and the cosine of its incidence angle (1 = head
on), so that the sensor model can drop grazing returns.

All beams of a scan share one origin, so instead of walking each ray through
the world, each object is drawn into the scan's beams, like a z-buffer over
the beam angle ("polar sweep"). Steps, per scan:

1. The beams' directions and their pseudo-angles: a trig-free number in
   [0, 4) that grows monotonically with the angle from -pi (the "diamond
   angle" of the direction), so that the beams, sorted by angle, are sorted
   by it.
2. For each object: skip it if it lies beyond the maximum range; otherwise
   the pseudo-angle interval it covers seen from the sensor (a segment: its
   two end points; a circle: its two tangent directions), widened by 1e-9 so
   that a beam through an end point or a tangent is not lost.
3. Binary search of the first beam in that interval; for the beams in it,
   the exact intersection (Cramer's rule for segments, the quadratic for
   circles), keeping the nearest per beam.

Each object costs O(log B + the beams it covers), not O(B), and no ray is
walked: a scan costs O(S + C + covered beams). Scans run in parallel
(``prange``). A brute-force kernel (every beam against every object) is the
reference in tests and in the benchmark; the two agree exactly. A sensor
inside a circle (a person walking through the robot) does not see that
circle; a beam parallel to a segment does not see it.

Glass (``cast_with_glass``): the opaque scene and the glass panes are cast
separately; a beam that meets a pane before anything opaque passes through
it, unless it meets the pane within ``return_within_deg`` of its normal,
where the pane returns it (a specular return).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from gridodom.errors import ValidationError

__all__ = ["Scene", "build_scene", "cast", "cast_with_glass", "NO_HIT"]

NO_HIT = np.inf  # range of a beam that meets nothing within the maximum range
_EPS = 1e-9  # nearest accepted hit distance (m) and the widening of angle intervals


@dataclass(frozen=True)
class Scene:
    """Static geometry prepared for ``cast`` (build with ``build_scene``)."""

    segments: np.ndarray  # (S, 4) float64 x0, y0, x1, y1 (m)
    circles: np.ndarray  # (C, 3) float64 cx, cy, r (m)
    seg_data: np.ndarray  # (S, 5) float64 x0, y0, ex, ey, 1/|e| (e = p1 - p0); zero-length segments dropped

    @property
    def num_objects(self) -> int:
        return len(self.segments) + len(self.circles)


def build_scene(segments, circles=None) -> Scene:
    """Validate and prepare segments (S, 4) and circles (C, 3) (m); either may be None."""
    segs = np.asarray(segments if segments is not None else np.zeros((0, 4)), np.float64)
    circ = np.asarray(circles if circles is not None else np.zeros((0, 3)), np.float64)
    segs = segs.reshape(-1, 4) if segs.size == 0 else segs
    circ = circ.reshape(-1, 3) if circ.size == 0 else circ
    if segs.ndim != 2 or segs.shape[1] != 4:
        raise ValidationError(f"segments: expected shape (S, 4), got {segs.shape}")
    if circ.ndim != 2 or circ.shape[1] != 3:
        raise ValidationError(f"circles: expected shape (C, 3), got {circ.shape}")
    if not np.all(np.isfinite(segs)):
        raise ValidationError(f"segments: non-finite value in segment {int(np.flatnonzero(~np.isfinite(segs).all(1))[0])}")
    bad = ~np.isfinite(circ).all(1) | (circ[:, 2] <= 0) if len(circ) else np.zeros(0, bool)
    if bad.any():
        raise ValidationError(f"circles: circle {int(np.flatnonzero(bad)[0])} is non-finite or has radius <= 0")
    e = segs[:, 2:] - segs[:, :2]
    length = np.linalg.norm(e, axis=1)
    keep = length > 0
    data = np.c_[segs[keep, :2], e[keep], 1.0 / length[keep]]
    return Scene(np.ascontiguousarray(segs), np.ascontiguousarray(circ), np.ascontiguousarray(data.reshape(-1, 5)))


# ---------------------------------------------------------------------------- kernels


@numba.njit(cache=True, inline="always")
def _hit_segment(ox, oy, dx, dy, x0, y0, ex, ey, best):
    """Distance t < ``best`` along the ray o + t d (|d| = 1) to the segment p0 + u e, else inf.

    Solves o + t d = p0 + u e (Cramer) and compares numerators with the
    determinant, so only an accepted hit pays for a division.
    """
    denom = dx * ey - dy * ex
    wx = x0 - ox
    wy = y0 - oy
    tn = wx * ey - wy * ex
    un = wx * dy - wy * dx
    if denom > 1e-12:
        if tn > 0.0 and un >= 0.0 and un <= denom and tn < best * denom:
            return tn / denom
    elif denom < -1e-12:  # parallel rays (|denom| tiny) graze the wall and see nothing
        if tn < 0.0 and un <= 0.0 and un >= denom and tn > best * denom:
            return tn / denom
    return np.inf


@numba.njit(cache=True, inline="always")
def _hit_circle(ox, oy, dx, dy, cx, cy, r, best):
    """Distance t < ``best`` to a circle seen from outside, else inf (inside: not seen)."""
    fx = ox - cx
    fy = oy - cy
    b = dx * fx + dy * fy
    if b > 0.0:  # the centre is behind
        return np.inf
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return np.inf
    disc = b * b - c
    if disc < 0.0:
        return np.inf
    t = -b - math.sqrt(disc)
    if t > _EPS and t < best:
        return t
    return np.inf


@numba.njit(cache=True, inline="always")
def _circle_cos(ox, oy, dx, dy, cx, cy, r, t):
    nx = (ox + t * dx - cx) / r
    ny = (oy + t * dy - cy) / r
    return abs(nx * dx + ny * dy)


@numba.njit(cache=True, inline="always")
def _pseudo(x, y):
    """Monotone stand-in in [0, 4) for the angle of (x, y) measured from -pi."""
    # the "diamond angle" of (-x, -y): 0 at -pi, 1 at -pi/2, 2 at 0, 3 at pi/2
    u, v = -x, -y
    s = abs(u) + abs(v)
    if s == 0.0:
        return 0.0
    if v >= 0.0:
        return 1.0 - u / s
    return 3.0 + u / s


@numba.njit(cache=True, inline="always")
def _first_at_least(p, n, x):
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) >> 1
        if p[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True, inline="always")
def _beam_range(p, n, lo, hi):
    """Beam index ranges [k0, k1) and [k2, k3) with pseudo-angle in [lo, hi] (wrapping past 4)."""
    if lo <= hi:
        return _first_at_least(p, n, lo), _first_at_least(p, n, math.nextafter(hi, 5.0)), 0, 0
    # the interval wraps through -pi: [lo, 4) and [0, hi]
    return _first_at_least(p, n, lo), n, 0, _first_at_least(p, n, math.nextafter(hi, 5.0))


@numba.njit(cache=True, inline="always")
def _interval(x0, y0, x1, y1):
    """Pseudo-angle interval [lo, hi] swept counter-clockwise from direction 0 to direction 1."""
    lo = _pseudo(x0, y0) - _EPS
    hi = _pseudo(x1, y1) + _EPS
    if lo < 0.0:
        lo += 4.0
    if hi >= 4.0:
        hi -= 4.0
    return lo, hi


# One kernel on purpose: the angular sweep keeps its active-segment state in locals across beams.
@numba.njit(cache=True)
def _sweep_scan(ox, oy, th, ang, n, seg_data, circs, moving, max_r, out_r, out_cos):
    """Ranges of one scan: ``ang[:n]`` sorted beam angles in the sensor frame."""
    c0 = math.cos(th)
    s0 = math.sin(th)
    dxs = np.empty(n)
    dys = np.empty(n)
    p = np.empty(n)
    best = np.full(n, np.inf)
    cosb = np.zeros(n)
    for k in range(n):
        ca = math.cos(ang[k])
        sa = math.sin(ang[k])
        dxs[k] = c0 * ca - s0 * sa
        dys[k] = s0 * ca + c0 * sa
        p[k] = _pseudo(ca, sa)
    r2 = max_r * max_r
    for j in range(seg_data.shape[0]):
        x0 = seg_data[j, 0]
        y0 = seg_data[j, 1]
        ex = seg_data[j, 2]
        ey = seg_data[j, 3]
        ax = x0 - ox
        ay = y0 - oy
        # nearest point of the segment: skip it when beyond the maximum range
        u = -(ax * ex + ay * ey) * seg_data[j, 4] * seg_data[j, 4]
        u = min(max(u, 0.0), 1.0)
        qx = ax + u * ex
        qy = ay + u * ey
        q2 = qx * qx + qy * qy
        if q2 >= r2:
            continue
        dmin = math.sqrt(q2)  # no beam meets the segment nearer than this
        bx = ax + ex
        by = ay + ey
        cross = ax * by - ay * bx
        if cross == 0.0:  # the segment points at the sensor: no beam meets it but edge-on
            continue
        # end points in the sensor frame
        lx0 = c0 * ax + s0 * ay
        ly0 = -s0 * ax + c0 * ay
        lx1 = c0 * bx + s0 * by
        ly1 = -s0 * bx + c0 * by
        if cross > 0.0:
            lo, hi = _interval(lx0, ly0, lx1, ly1)
        else:
            lo, hi = _interval(lx1, ly1, lx0, ly0)
        k0, k1, k2, k3 = _beam_range(p, n, lo, hi)
        for rng_i in range(2):
            a = k0 if rng_i == 0 else k2
            b = k1 if rng_i == 0 else k3
            for k in range(a, b):
                if best[k] <= dmin:  # hidden behind what this beam already hit
                    continue
                t = _hit_segment(ox, oy, dxs[k], dys[k], x0, y0, ex, ey, best[k])
                if t < best[k]:
                    best[k] = t
                    cosb[k] = abs(dxs[k] * ey - dys[k] * ex) * seg_data[j, 4]
    n_static = circs.shape[0]
    for j in range(n_static + moving.shape[0]):
        if j < n_static:
            cx, cy, r = circs[j, 0], circs[j, 1], circs[j, 2]
        else:
            cx, cy, r = moving[j - n_static, 0], moving[j - n_static, 1], moving[j - n_static, 2]
        fx = cx - ox
        fy = cy - oy
        d2 = fx * fx + fy * fy
        if d2 <= r * r:  # the sensor is inside: not seen
            continue
        d = math.sqrt(d2)
        if d - r >= max_r:
            continue
        # tangent directions: the centre direction turned by +-asin(r / d)
        sn = r / d
        cs = math.sqrt(max(1.0 - sn * sn, 0.0))
        lx = c0 * fx + s0 * fy
        ly = -s0 * fx + c0 * fy
        lo, hi = _interval(cs * lx + sn * ly, -sn * lx + cs * ly, cs * lx - sn * ly, sn * lx + cs * ly)
        k0, k1, k2, k3 = _beam_range(p, n, lo, hi)
        for rng_i in range(2):
            a = k0 if rng_i == 0 else k2
            b = k1 if rng_i == 0 else k3
            for k in range(a, b):
                if best[k] <= d - r:
                    continue
                t = _hit_circle(ox, oy, dxs[k], dys[k], cx, cy, r, best[k])
                if t < best[k]:
                    best[k] = t
                    cosb[k] = _circle_cos(ox, oy, dxs[k], dys[k], cx, cy, r, t)
    for k in range(n):
        if best[k] < max_r:
            out_r[k] = best[k]
            out_cos[k] = cosb[k]
        else:
            out_r[k] = np.inf
            out_cos[k] = 0.0


@numba.njit(cache=True, parallel=True)
def _sweep_all(poses, angles, counts, max_r, seg_data, circs, moving, out_r, out_cos):
    for s in numba.prange(angles.shape[0]):
        _sweep_scan(poses[s, 0], poses[s, 1], poses[s, 2], angles[s], counts[s], seg_data, circs,
                    moving[s], max_r, out_r[s], out_cos[s])


@numba.njit(cache=True, parallel=True)
def _brute_all(poses, angles, counts, max_r, seg_data, circs, moving, out_r, out_cos):
    """Reference: every beam against every object."""
    m, b = angles.shape
    for i in numba.prange(m * b):
        s = i // b
        k = i - s * b
        if k >= counts[s]:
            continue
        ox, oy = poses[s, 0], poses[s, 1]
        c0, s0 = math.cos(poses[s, 2]), math.sin(poses[s, 2])
        ca, sa = math.cos(angles[s, k]), math.sin(angles[s, k])
        dx = c0 * ca - s0 * sa  # as in the sweep, so that both give the same bits
        dy = s0 * ca + c0 * sa
        best = np.inf
        cb = 0.0
        for j in range(seg_data.shape[0]):
            d = seg_data[j]
            t = _hit_segment(ox, oy, dx, dy, d[0], d[1], d[2], d[3], best)
            if t < best:
                best = t
                cb = abs(dx * d[3] - dy * d[2]) * d[4]
        n_static = circs.shape[0]
        for j in range(n_static + moving.shape[1]):
            c = circs[j] if j < n_static else moving[s, j - n_static]
            t = _hit_circle(ox, oy, dx, dy, c[0], c[1], c[2], best)
            if t < best:
                best = t
                cb = _circle_cos(ox, oy, dx, dy, c[0], c[1], c[2], t)
        out_r[s, k] = best if best < max_r else np.inf
        out_cos[s, k] = cb if best < max_r else 0.0


@numba.njit(cache=True, parallel=True)
def _prepare(angles, wrapped, counts):
    """Wrap angles to [-pi, pi) into ``wrapped``, count beams; True if each scan is sorted, NaN last."""
    m, b = angles.shape
    ok = np.ones(m, np.bool_)
    two_pi = 2.0 * math.pi
    for s in numba.prange(m):
        n = 0
        prev = -np.inf
        for k in range(b):
            a = angles[s, k]
            if math.isfinite(a):
                w = (a + math.pi) % two_pi - math.pi
                if w >= math.pi:
                    w -= two_pi
                wrapped[s, k] = w
                if n < k or w < prev:  # a beam after padding, or out of order
                    ok[s] = False
                prev = w
                n += 1
            else:
                wrapped[s, k] = np.nan
        counts[s] = n
    return ok.all()


def cast(scene: Scene, poses, angles, max_range_m: float, moving=None,
         brute_force: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Exact ranges of beams from sensor poses.

    poses:  (M, 3) (or (3,)) sensor poses x, y, theta in the world (m, rad)
    angles: (M, B) (or (B,), shared by every scan) beam angles in the sensor frame (rad),
            any order, NaN = no beam
    max_range_m: beams that meet nothing nearer return ``inf``
    moving: (M, K, 3) circles (cx, cy, r) present only in scan m, or None
    Returns ranges (M, B) float64 (inf: no hit within range, NaN: no beam) and
    the absolute cosine of the incidence angle (M, B) float32 (0 where no hit).
    """
    if not (isinstance(max_range_m, (int, float, np.floating)) and math.isfinite(max_range_m)
            and max_range_m > 0):
        raise ValidationError(f"max_range_m must be a finite number > 0, got {max_range_m}")
    p = np.asarray(poses, np.float64)
    single = p.shape == (3,)
    p = p.reshape(1, 3) if single else p
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValidationError(f"poses: expected shape (M, 3) or (3,), got {np.shape(poses)}")
    if not np.all(np.isfinite(p)):
        raise ValidationError(f"poses: non-finite pose at scan {int(np.flatnonzero(~np.isfinite(p).all(1))[0])}")
    a = np.asarray(angles, np.float64)
    if a.ndim == 1:
        a = np.broadcast_to(a, (len(p), len(a)))
    if a.ndim != 2 or a.shape[0] != len(p):
        raise ValidationError(f"angles: expected shape (M, B) with M = {len(p)} or (B,), got {np.shape(angles)}")
    if moving is None:
        mv = np.zeros((len(p), 0, 3))
    else:
        mv = np.ascontiguousarray(moving, np.float64)
        if mv.ndim != 3 or mv.shape[0] != len(p) or mv.shape[2] != 3:
            raise ValidationError(f"moving: expected shape ({len(p)}, K, 3), got {mv.shape}")
    # the sweep wants each scan's beams sorted by angle in [-pi, pi), NaN last
    wrapped = np.empty(a.shape)
    counts = np.empty(len(a), np.int64)
    order = None
    if not _prepare(a, wrapped, counts):
        order = np.argsort(wrapped, axis=1, kind="stable")  # NaN sorts last
        wrapped = np.ascontiguousarray(np.take_along_axis(wrapped, order, axis=1))
        counts = np.isfinite(wrapped).sum(1).astype(np.int64)
    out_r = np.full(a.shape, np.nan)
    out_c = np.zeros(a.shape, np.float32)
    kernel = _brute_all if brute_force else _sweep_all
    kernel(p, wrapped, counts, float(max_range_m), scene.seg_data, scene.circles, mv, out_r, out_c)
    if order is not None:
        back_r = np.empty_like(out_r)
        back_c = np.empty_like(out_c)
        np.put_along_axis(back_r, order, out_r, axis=1)
        np.put_along_axis(back_c, order, out_c, axis=1)
        out_r, out_c = back_r, back_c
    if single:
        return out_r[0], out_c[0]
    return out_r, out_c


def cast_with_glass(scene: Scene, glass: Scene, poses, angles, max_range_m: float, moving=None,
                    return_within_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``cast`` in a world with glass panes ``glass`` in front of the opaque ``scene``.

    A beam passes through a pane (it returns what lies behind) unless it meets it
    within ``return_within_deg`` of the pane's normal (0: glass never returns).
    Shapes and units as ``cast``; the moving circles are opaque.
    """
    r, c = cast(scene, poses, angles, max_range_m, moving)
    if glass.num_objects == 0 or return_within_deg <= 0:  # (a float32 cosine of 1 is not "within 0 deg")
        return r, c
    rg, cg = cast(glass, poses, angles, max_range_m)
    with np.errstate(invalid="ignore"):
        mirror = (rg < r) & (cg >= np.float32(math.cos(math.radians(return_within_deg))))
    return np.where(mirror, rg, r), np.where(mirror, cg, c)
