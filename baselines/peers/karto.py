"""Adapter for the Karto correlative scan matcher (PyPI ``karto-scanmatcher``, extra ``peers``).

``karto-scanmatcher`` wraps the ScanMatcher of OpenKarto (the matcher that
slam_toolbox uses) with pybind11. Its API, read off the installed module:
``LaserScanConfig(min_angle, max_angle, angle_increment, min_range, max_range,
range_threshold, name)``, ``LocalizedRangeScan(config, ranges, odom_pose,
corrected_pose, num, time)``, ``Wrapper(ScanMatcherConfig()).match_scan(query,
[base, ...], penalize, refine) -> MatchResult(best_pose, covariance, response)``.
The query's corrected pose is the centre of the search; ``best_pose`` is the
query's pose in the frame of the base scans, our relative pose when the base
sits at the origin. Karto searches ``+- search_size / 2`` in x and y at twice
the resolution, then (``refine``) at the resolution, and ``+- coarse angle
offset`` in headings.

Karto needs evenly spaced beams; scans whose angles are not evenly spaced are
binned (minimum range per bin, like the second paper's panoramic input).
Invalid beams are passed beyond ``range_threshold_m``, which Karto ignores.
The module is imported lazily: everything else works without it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridodom import se2
from gridodom.errors import ConfigError, GridodomError
from gridodom.evaluation import Estimates
from gridodom.scan import Scan, Sequence

__all__ = ["KartoConfig", "KartoOdometry", "karto_available", "karto_match", "uniform_beams"]


@dataclass(frozen=True)
class KartoConfig:
    """Options of the Karto peer (OpenKarto ScanMatcher parameters, units in the names)."""

    resolution_m: float = 0.01  # correlation grid cell (fine search step)
    search_size_m: float = 0.8  # side of the square search: +- 0.4 m around the guess
    smear_deviation_m: float = 0.03  # blur of the correlation grid
    coarse_angle_offset_deg: float = 20.0  # search +- this in heading
    coarse_angle_resolution_deg: float = 2.0  # coarse heading step
    fine_angle_resolution_deg: float = 0.2  # fine heading step (refine)
    range_threshold_m: float = 40.0  # beams beyond are ignored
    penalize: bool = False  # Karto's penalty on distance from the guess (a zero-motion prior)
    refine: bool = True  # the fine search after the coarse one
    distance_variance_penalty: float = 0.5  # Karto defaults for the penalty
    angle_variance_penalty_deg: float = 20.0
    minimum_distance_penalty: float = 1.0
    minimum_angle_penalty: float = 0.9
    use_response_expansion: bool = True
    min_response: float = 0.05  # a lower response is a failed match
    use_odometry_prior: bool = False  # centre the search on the odometry increment

    def __post_init__(self):
        for name in ("resolution_m", "search_size_m", "smear_deviation_m", "coarse_angle_offset_deg",
                     "coarse_angle_resolution_deg", "fine_angle_resolution_deg", "range_threshold_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"KartoConfig.{name} must be > 0, got {v}")
        if not 0 <= self.min_response < 1:
            raise ConfigError(f"KartoConfig.min_response must be in [0, 1), got {self.min_response}")


def karto_available() -> bool:
    try:
        import karto_scanmatcher  # noqa: F401
    except ImportError:
        return False
    return True


def _module():
    try:
        import karto_scanmatcher
    except ImportError as e:
        raise GridodomError(
            "the Karto peer needs the optional package karto-scanmatcher: "
            "pip install karto-scanmatcher (or the 'peers' extra)") from e
    return karto_scanmatcher


def uniform_beams(scan: Scan, tol_rad: float = 1e-4) -> tuple[np.ndarray, float, float]:
    """(ranges (B,), first angle, increment) on evenly spaced beams; NaN = no return.

    Evenly spaced scans pass through; others are binned between their first and
    last angle into as many bins as beams, each bin keeping its minimum range.
    """
    a = scan.angles.astype(np.float64)
    r = scan.ranges.astype(np.float64)
    order = np.argsort(a, kind="stable")
    a, r = a[order], r[order]
    if len(a) < 2:
        raise GridodomError(f"Karto peer: a scan needs at least 2 beams, got {len(a)}")
    d = np.diff(a)
    inc = float(np.median(d))
    if inc > 0 and np.all(np.abs(d - inc) <= tol_rad):
        return r, float(a[0]), inc
    n = len(a)
    inc = (a[-1] - a[0]) / (n - 1)
    if not inc > 0:
        raise GridodomError("Karto peer: all beam angles are equal")
    b = np.clip(np.rint((a - a[0]) / inc).astype(np.int64), 0, n - 1)
    out = np.full(n, np.inf)
    np.minimum.at(out, b, np.where(np.isfinite(r), r, np.inf))
    out[~np.isfinite(out)] = np.nan
    return out, float(a[0]), float(inc)


class _Karto:
    """One Karto matcher configured from a KartoConfig."""

    def __init__(self, config: KartoConfig):
        k = _module()
        self.k = k
        self.config = config
        mc = k.ScanMatcherConfig()
        mc.resolution = config.resolution_m
        mc.search_size = config.search_size_m
        mc.smear_deviation = config.smear_deviation_m
        mc.coarse_search_angle_offset = np.radians(config.coarse_angle_offset_deg)
        mc.coarse_angle_resolution = np.radians(config.coarse_angle_resolution_deg)
        mc.fine_search_angle_resolution = np.radians(config.fine_angle_resolution_deg)
        mc.range_threshold = config.range_threshold_m
        mc.distance_variance_penalty = config.distance_variance_penalty
        mc.angle_variance_penalty = np.radians(config.angle_variance_penalty_deg)
        mc.minimum_distance_penalty = config.minimum_distance_penalty
        mc.minimum_angle_penalty = config.minimum_angle_penalty
        mc.use_response_expansion = config.use_response_expansion
        self.wrapper = k.Wrapper(mc)

    def scan(self, scan: Scan, pose, num: int):
        k, c = self.k, self.config
        r, a0, inc = uniform_beams(scan)
        far = c.range_threshold_m + 1.0
        r = np.where(np.isfinite(r), r, far)
        lc = k.LaserScanConfig(a0, a0 + inc * (len(r) - 1), inc, float(scan.min_range_m), far,
                               c.range_threshold_m, "laser")
        p = k.Pose2(float(pose[0]), float(pose[1]), float(pose[2]))
        return k.LocalizedRangeScan(lc, r.tolist(), p, p, num, float(scan.timestamp))

    def match(self, reference: Scan, query: Scan, init=None):
        init = np.zeros(3) if init is None else np.asarray(init, np.float64).reshape(3)
        base = self.scan(reference, (0.0, 0.0, 0.0), 0)
        q = self.scan(query, init, 1)
        res = self.wrapper.match_scan(q, [base], self.config.penalize, self.config.refine)
        pose = np.array([res.best_pose.x, res.best_pose.y, float(se2.wrap_angle(res.best_pose.yaw))])
        cov = np.array(res.covariance, np.float64).reshape(3, 3)
        return pose, cov, float(res.response)


def karto_match(reference: Scan, query: Scan, init=None, config: KartoConfig | None = None):
    """One Karto match: (pose (3,) of query in reference, covariance (3, 3) in Karto's frame, response)."""
    return _Karto(config or KartoConfig()).match(reference, query, init)


def _local_cov(cov: np.ndarray, theta: float) -> np.ndarray:
    """Karto's (x, y, theta) covariance in the reference frame -> the frame of the estimate."""
    c, s = np.cos(theta), np.sin(theta)
    j = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return j @ cov @ j.T


class KartoOdometry:
    """Scan-to-scan odometry with Karto's matcher: a ``gridodom.evaluation.PairEstimator``."""

    name = "karto"

    def __init__(self, config: KartoConfig | None = None):
        self.config = config or KartoConfig()
        self._karto = _Karto(self.config)

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        poses = np.zeros((len(prev), 3))
        cov = np.zeros((len(prev), 3, 3))
        ok = np.zeros(len(prev), bool)
        for n, (i, j) in enumerate(zip(prev, cur)):
            init = None
            if self.config.use_odometry_prior and seq.odometry is not None:
                init = se2.relative(seq.odometry[i], seq.odometry[j])
            ref, qry = seq.scan(int(i)), seq.scan(int(j))
            if ref.num_valid < 3 or qry.num_valid < 3:
                continue  # Karto has nothing to match: flagged
            pose, c, response = self._karto.match(ref, qry, init)
            poses[n], cov[n] = pose, _local_cov(c, pose[2])
            ok[n] = response > self.config.min_response and np.all(np.isfinite(pose))
        return Estimates(poses, cov, ok)
