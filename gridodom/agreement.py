"""How well two scans agree under a relative pose: the share of their points the other scan confirms.

A check of an estimate, not a matcher: nothing here searches. The network's
keyframe search (``gridodom.odometer.NetworkEstimator``) asks it which of
several answers the scans themselves support. Only points the other scan
could have seen count (inside its field of view and its farthest return), so
that a scanner of 180 deg driving a metre forwards is not punished for the
wall behind it that only the first scan saw.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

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


def _points(ranges, angles):
    ok = np.isfinite(ranges) & np.isfinite(angles) & (ranges > 0)
    r, a = ranges[ok].astype(np.float64), angles[ok].astype(np.float64)
    return np.column_stack([r * np.cos(a), r * np.sin(a)]), (float(r.max()) if len(r) else 0.0)


def _visible(points, fov, max_range) -> np.ndarray:
    start, width = fov
    bearing = np.mod(np.arctan2(points[:, 1], points[:, 0]) - start, 2 * np.pi)
    return (bearing <= width) & (np.hypot(points[:, 0], points[:, 1]) <= max_range)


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
    out = np.zeros(poses.shape[:2])
    for j in range(m):
        p0, far0 = _points(ranges0[j], angles0[j])
        p1, far1 = _points(ranges1[j], angles1[j])
        if not len(p0) or not len(p1):
            continue
        t0, t1 = cKDTree(p0), cKDTree(p1)
        fov0, fov1 = field_of_view(angles0[j]), field_of_view(angles1[j])
        for i, pose in enumerate(poses[:, j]):
            q1 = se2.transform_points(pose, p1)  # scan 1 in scan 0's frame
            q0 = se2.transform_points(se2.inverse(pose), p0)  # scan 0 in scan 1's frame
            v1, v0 = q1[_visible(q1, fov0, far0)], q0[_visible(q0, fov1, far1)]
            if not len(v1) + len(v0):
                continue
            d1 = t0.query(v1, distance_upper_bound=tol_m)[0] if len(v1) else np.zeros(0)
            d0 = t1.query(v0, distance_upper_bound=tol_m)[0] if len(v0) else np.zeros(0)
            out[i, j] = (np.sum(d1 < tol_m) + np.sum(d0 < tol_m)) / (len(v1) + len(v0))
    return out
