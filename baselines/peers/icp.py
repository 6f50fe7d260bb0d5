"""Adapters for two ICP peers (extra ``peers``): small_gicp (PyPI ``small-gicp``) and KISS-ICP (``kiss-icp``).

Both are 3D: a scan's points go in at z = 0. For GICP they are stacked at
z = -``stack_m``, 0, +``stack_m``: flat points give GICP no usable local
covariances (it then equals point-to-point ICP). The result is projected
back to SE(2) (x, y, yaw).

- ``SmallGICPOdometry``: scan-to-scan ``small_gicp.align`` of the current scan
  (source) onto the previous one (target), started from zero motion or from
  the wheel-odometry increment; its covariance is the (tx, ty, yaw) block of
  the inverse Hessian.
- ``KissICPOdometry``: the KISS-ICP pipeline (scan-to-local-map) fed the scans
  in order; its own constant-velocity prediction, or the odometry increment
  as the prediction. Scan-to-map: it needs the pairs of a sequence in order,
  and restarts when a sequence starts again. It gives no covariance.

Each library's thread pool is capped at ``num_threads`` (default 1: on a
2-core machine with anything else running, 2 OpenMP threads stall).
Libraries are imported lazily with a friendly error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridodom import se2
from gridodom.errors import ConfigError
from gridodom.evaluation import Estimates
from gridodom.scan import Sequence

__all__ = ["SmallGICPConfig", "SmallGICPOdometry", "KissICPConfig", "KissICPOdometry", "to_se3", "to_se2"]


def _import(name: str, package: str):
    try:
        return __import__(name, fromlist=["_"])
    except ImportError as e:
        raise ImportError(f"{package} is not installed (pip install -e '.[peers]')") from e


def to_se3(pose: np.ndarray) -> np.ndarray:
    """(3,) x, y, theta -> (4, 4) homogeneous transform."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = [x, y]
    return T


def to_se2(T: np.ndarray) -> np.ndarray:
    """(4, 4) -> (3,) x, y, yaw (the rotation's heading about z)."""
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])])


def _points3(seq: Sequence, i: int, z_levels) -> np.ndarray:
    p = seq.points(i)
    return np.concatenate([np.c_[p, np.full(len(p), z)] for z in z_levels]).astype(np.float64)


@dataclass(frozen=True)
class SmallGICPConfig:
    registration_type: str = "GICP"  # GICP | ICP | PLANE_ICP (small_gicp's names)
    stack_m: float = 0.5  # GICP: copies of the scan at z = -stack, 0, +stack
    downsampling_resolution_m: float = 0.05
    max_correspondence_distance_m: float = 1.0
    max_iterations: int = 50
    use_odometry_prior: bool = False  # start from the odometry increment (else zero motion)
    num_threads: int = 1
    min_inlier_share: float = 0.3  # fewer inliers than this share of the source points: failed

    def __post_init__(self):
        if self.registration_type not in ("GICP", "ICP", "PLANE_ICP", "VGICP"):
            raise ConfigError(f"small_gicp registration_type {self.registration_type!r} unknown")


class SmallGICPOdometry:
    """``PairEstimator`` over small_gicp (see the module docstring)."""

    def __init__(self, config: SmallGICPConfig = SmallGICPConfig(), name: str = ""):
        self.config = config
        self.name = name or f"small-gicp-{config.registration_type.lower()}"
        self._lib = _import("small_gicp", "small-gicp")

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        cfg = self.config
        z = (-cfg.stack_m, 0.0, cfg.stack_m) if cfg.registration_type in ("GICP", "VGICP") else (0.0,)
        poses, covs, ok = np.zeros((len(prev), 3)), np.full((len(prev), 3, 3), np.nan), np.zeros(len(prev), bool)
        for k, (i, j) in enumerate(zip(np.asarray(prev), np.asarray(cur))):
            target, source = _points3(seq, int(i), z), _points3(seq, int(j), z)
            if len(target) < 10 * len(z) or len(source) < 10 * len(z):
                continue
            guess = se2.relative(seq.odometry[i], seq.odometry[j]) if cfg.use_odometry_prior and \
                seq.odometry is not None else np.zeros(3)
            res = self._lib.align(target, source, to_se3(guess), registration_type=cfg.registration_type,
                                  downsampling_resolution=cfg.downsampling_resolution_m,
                                  max_correspondence_distance=cfg.max_correspondence_distance_m,
                                  num_threads=cfg.num_threads, max_iterations=cfg.max_iterations)
            poses[k] = to_se2(np.asarray(res.T_target_source))
            n_src = self._lib.voxelgrid_sampling(source, cfg.downsampling_resolution_m).size()  # what align used
            ok[k] = bool(res.converged) and res.num_inliers >= cfg.min_inlier_share * n_src
            H = np.asarray(res.H)  # tangent order (rx, ry, rz, tx, ty, tz)
            try:
                C = np.linalg.inv(H)[np.ix_([3, 4, 2], [3, 4, 2])]
                covs[k] = 0.5 * (C + C.T)
            except np.linalg.LinAlgError:
                pass
        return Estimates(poses, covs, ok)


@dataclass(frozen=True)
class KissICPConfig:
    voxel_size_m: float = 0.5  # KISS-ICP's voxel (its default is max_range / 100)
    max_range_m: float = 30.0
    min_range_m: float = 0.0
    use_odometry_prior: bool = False  # the odometry increment as the prediction (else constant velocity)
    num_threads: int = 1


class KissICPOdometry:
    """``PairEstimator`` over the KISS-ICP pipeline (see the module docstring)."""

    def __init__(self, config: KissICPConfig = KissICPConfig(), name: str = ""):
        self.config = config
        self.name = name or ("kiss-icp-odom" if config.use_odometry_prior else "kiss-icp")
        self._mod = _import("kiss_icp.kiss_icp", "kiss-icp")
        self._cfgmod = _import("kiss_icp.config", "kiss-icp")
        self._state = None  # (sequence name, last scan index fed, pipeline)

    def _pipeline(self):
        c = self._cfgmod.KISSConfig()
        c.data.max_range, c.data.min_range, c.data.deskew = self.config.max_range_m, self.config.min_range_m, False
        c.mapping.voxel_size = self.config.voxel_size_m
        c.registration.max_num_threads = self.config.num_threads
        return self._mod.KissICP(c)

    def _feed(self, kiss, seq: Sequence, i: int, guess: np.ndarray | None) -> np.ndarray:
        if guess is not None:
            kiss.last_delta = to_se3(guess)
        pts = _points3(seq, i, (0.0,))
        kiss.register_frame(pts, np.zeros(len(pts)))
        return kiss.last_pose.copy()

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev, cur = np.asarray(prev), np.asarray(cur)
        out = np.zeros((len(prev), 3))
        for k, (i, j) in enumerate(zip(prev, cur)):
            if self._state is None or self._state[0] != seq.name or self._state[1] != i:
                kiss = self._pipeline()  # a new sequence, or pairs out of order: start again at scan i
                self._state = (seq.name, int(i), kiss, self._feed(kiss, seq, int(i), None))
            name, _, kiss, pose_i = self._state
            guess = se2.relative(seq.odometry[i], seq.odometry[j]) if self.config.use_odometry_prior and \
                seq.odometry is not None else None
            pose_j = self._feed(kiss, seq, int(j), guess)
            out[k] = to_se2(np.linalg.inv(pose_i) @ pose_j)
            self._state = (name, int(j), kiss, pose_j)
        return Estimates(out)
