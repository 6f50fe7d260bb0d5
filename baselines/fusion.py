"""Fusion with wheel odometry: the scan estimate and the odometry increment, weighted by their covariances.

For a pair (i, j) with scan estimate ``z`` (covariance ``R``) and odometry
increment ``u = inv(O_i) * O_j`` (covariance ``Q`` from ``OdometryNoise``),
both as (dx, dy, dtheta) of the same relative pose, the fused estimate is the
information-weighted mean ``x = z + K (u - z)``, ``K = R (R + Q)^-1``,
``P = (I - K) R`` (the angle difference wrapped). Along a corridor the
matcher's covariance is long in the corridor's direction and the wheels win
there; in a turn the scan wins the heading. A pair the matcher failed takes
the odometry increment and ``Q``; a sequence without odometry passes the scan
estimate through.

Steps: ``odometry_covariance`` (the noise model), ``fuse`` (arrays in, arrays
out), ``FusedOdometry`` (a ``PairEstimator`` around any other).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gridodom import se2
from gridodom.evaluation import Estimates
from gridodom.metrics import degenerate_covariances
from gridodom.scan import Sequence

__all__ = ["OdometryNoise", "odometry_covariance", "fuse", "FusedOdometry", "fit_odometry_noise",
           "odometry_slip_share"]


@dataclass
class OdometryNoise:
    """Standard deviations of one odometry increment: a floor plus terms growing with the motion.

    The defaults are round values of ``fit_odometry_noise`` on the wheel odometry of indoor SICK-era
    robots; fit your robot's on a log with reference poses.
    """

    trans_floor_m: float = 0.03  # per step, however short
    trans_per_m: float = 0.03  # grows with the distance driven
    rot_floor_deg: float = 1.2  # per step
    rot_per_deg: float = 0.05  # grows with the turn
    rot_deg_per_m: float = 1.0  # grows with the distance driven (wheel slip)

    def __post_init__(self):
        for k, v in vars(self).items():
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"OdometryNoise.{k} must be finite and >= 0, got {v}")
        if self.trans_floor_m <= 0 or self.rot_floor_deg <= 0:
            raise ValueError("OdometryNoise: the floors must be > 0 (a zero floor makes a singular covariance)")


def odometry_covariance(u: np.ndarray, noise: OdometryNoise) -> np.ndarray:
    """(M, 3, 3) diagonal covariances of the (M, 3) odometry increments ``u``."""
    u = np.asarray(u, np.float64).reshape(-1, 3)
    dist = np.hypot(u[:, 0], u[:, 1])
    turn_deg = np.degrees(np.abs(u[:, 2]))
    s_t = noise.trans_floor_m + noise.trans_per_m * dist
    s_r = np.radians(noise.rot_floor_deg + noise.rot_per_deg * turn_deg + noise.rot_deg_per_m * dist)
    cov = np.zeros((len(u), 3, 3))
    cov[:, 0, 0] = cov[:, 1, 1] = s_t**2
    cov[:, 2, 2] = s_r**2
    return cov


def fuse(z: np.ndarray, R: np.ndarray, u: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Information-weighted mean of (M, 3) estimates ``z`` (covariances (M, 3, 3) ``R``) and ``u`` (``Q``).

    Pairs whose ``R`` is degenerate take ``u`` and ``Q``.
    """
    z, u = np.asarray(z, np.float64).reshape(-1, 3), np.asarray(u, np.float64).reshape(-1, 3)
    R, Q = np.asarray(R, np.float64).reshape(-1, 3, 3), np.asarray(Q, np.float64).reshape(-1, 3, 3)
    x, P = u.copy(), Q.copy()
    good = ~degenerate_covariances(R)
    if good.any():
        d = u[good] - z[good]
        d[:, 2] = se2.wrap_angle(d[:, 2])
        K = R[good] @ np.linalg.inv(R[good] + Q[good])  # (G, 3, 3)
        x[good] = z[good] + np.einsum("nij,nj->ni", K, d)
        x[good, 2] = se2.wrap_angle(x[good, 2])
        Pg = R[good] - K @ R[good]
        P[good] = 0.5 * (Pg + np.swapaxes(Pg, 1, 2))
    return x, P


class FusedOdometry:
    """``PairEstimator``: ``inner``'s estimates fused with the sequence's odometry (see the module docstring)."""

    def __init__(self, inner, noise: OdometryNoise | None = None, name: str = ""):
        self.inner = inner
        self.noise = noise or OdometryNoise()
        self.name = name or f"{inner.name}+odometry"

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        out = self.inner.estimate(seq, prev, cur)
        if seq.odometry is None:
            return out
        u = se2.relative(seq.odometry[prev], seq.odometry[cur])
        Q = odometry_covariance(u, self.noise)
        R = out.cov if out.cov is not None else np.full((len(u), 3, 3), np.nan)
        R = np.where(out.ok[:, None, None], R, np.nan)  # a failed match leaves the wheels alone
        x, P = fuse(np.where(out.ok[:, None], out.poses, 0.0), R, u, Q)
        return Estimates(x, P)

    def __getattr__(self, key):  # counters, parameter count: the inner method's
        if key == "inner":
            raise AttributeError(key)
        return getattr(self.inner, key)


def _odometry_errors(sequences: list[Sequence], who: str) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) errors of the odometry increments against the reference and the (N, 3) increments."""
    errs, incs = [], []
    for s in sequences:
        if s.odometry is None or s.poses is None:
            continue
        ref = se2.relative_steps(s.poses)
        u = se2.relative(s.odometry[:-1], s.odometry[1:])
        errs.append(se2.relative(ref, u))
        incs.append(u)
    if not errs:
        raise ValueError(f"{who}: no sequence with both odometry and reference poses")
    return np.concatenate(errs), np.concatenate(incs)


def odometry_slip_share(sequences: list[Sequence], noise: OdometryNoise, sigmas: float = 5.0) -> float:
    """The share of steps whose odometry error exceeds ``sigmas`` standard deviations of ``noise`` in
    translation or heading: slips, which a Gaussian prior does not expect (``prior_outlier_weight``)."""
    e, u = _odometry_errors(sequences, "odometry_slip_share")
    sd = np.sqrt(odometry_covariance(u, noise)[:, [0, 2], [0, 2]])
    e_t = np.hypot(e[:, 0], e[:, 1]) / np.sqrt(2.0)  # per axis
    e_r = np.abs(se2.wrap_angle(e[:, 2]))
    return float(np.mean((e_t > sigmas * sd[:, 0]) | (e_r > sigmas * sd[:, 1])))


def fit_odometry_noise(sequences: list[Sequence]) -> OdometryNoise:
    """The ``OdometryNoise`` that maximises the Gaussian likelihood of the odometry errors against the
    reference poses of ``sequences`` (a coarse grid over each coefficient; for choosing defaults on
    data held out from the evaluation)."""
    e, u = _odometry_errors(sequences, "fit_odometry_noise")
    dist, turn = np.hypot(u[:, 0], u[:, 1]), np.degrees(np.abs(u[:, 2]))
    et2, er2 = np.sum(e[:, :2] ** 2, axis=1), np.degrees(e[:, 2]) ** 2

    def nll(sigma, sq, dof):  # Gaussian negative log-likelihood up to a constant
        return float(np.sum(dof * np.log(sigma) + sq / (2 * sigma**2)))

    grid = np.concatenate([[0.0], np.geomspace(1e-3, 3.0, 40)])
    floors = np.geomspace(1e-4, 0.5, 48)  # down to 0.1 mm: simulated odometry has no floor
    best_t = min(((f, a) for f in floors for a in grid), key=lambda p: nll(p[0] + p[1] * dist, et2, 2))
    floors_deg = np.geomspace(1e-3, 10.0, 48)
    best_r = min(((f, a, b) for f in floors_deg for a in grid[:25] for b in np.concatenate([[0.0], np.geomspace(0.01, 30, 25)])),
                 key=lambda p: nll(p[0] + p[1] * turn + p[2] * dist, er2, 1))
    return OdometryNoise(float(best_t[0]), float(best_t[1]), float(best_r[0]), float(best_r[1]), float(best_r[2]))
