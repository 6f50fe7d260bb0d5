"""Covariance of a correlative match from the score distribution (Olson 2009, Sec. IV).

Olson treats the scores over the search volume as an (unnormalised)
distribution of the pose, ``p(x_i) ~ exp(beta * (S_i - S_best))`` with the
score ``S`` in "points" (sum of per-point likelihoods), and takes its moments:

    u = sum_i p_i x_i / sum_i p_i,    Sigma = sum_i p_i (x_i - u)(x_i - u)^T / sum_i p_i

Candidates with ``p < truncation * p(best)`` are left out; the branch and
bound finds all the others without scoring the whole volume (so a long
corridor, whose scores stay high along it, gets its long ellipse). The lattice
itself adds ``step^2 / 12`` per axis. The result is expressed in the frame
of the estimate (the metrics' error ``E = inv(T) * T^``) and calibrated:

    Sigma_out = scale * Sigma + diag(floor_m^2, floor_m^2, floor_rad^2)

``beta``, ``scale`` and the floors are stored in the config (configs/csm.yaml
records where their values came from).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from baselines.csm.lookup import QMAX
from baselines.csm.search import NO_SCORE, SearchWindow, discretize, exhaustive_scores

__all__ = ["score_drop", "score_threshold", "score_covariance", "volume_covariance", "neighbourhood_covariance",
           "uniform_covariance", "to_local_frame", "calibrate"]


def score_drop(beta: float, truncation: float) -> int:
    """Largest integer score drop below the best whose weight is at least ``truncation`` of the best's."""
    return int(np.floor(np.log(1.0 / truncation) / beta * QMAX))  # log(1/truncation) / beta points


def score_threshold(best_score: int, beta: float, truncation: float) -> int:
    """Lowest integer score whose weight is at least ``truncation`` of the best's."""
    return int(best_score - score_drop(beta, truncation))


def lattice_variance(window: SearchWindow) -> np.ndarray:
    """diag(res^2, res^2, step^2) / 12: the spread of a pose known only to a lattice cell."""
    r, a = window.resolution_m, window.angular_step_rad
    return np.diag([r * r, r * r, a * a]) / 12.0


def score_covariance(cands: np.ndarray, window: SearchWindow, beta: float) -> np.ndarray:
    """Moments of ``exp(beta (S - S_max))`` over candidates (n, 4) ``(k, dr, dc, score)``.

    Indices are shifted (>= 0) like ``search.best_of_volume``; the covariance is
    of (x, y, theta) in the reference frame, plus the lattice variance.
    """
    cands = np.asarray(cands, np.int64).reshape(-1, 4)
    if len(cands) == 0:
        return lattice_variance(window)
    s = cands[:, 3].astype(np.float64) / QMAX
    w = np.exp(beta * (s - s.max()))
    x = np.stack([
        (cands[:, 2] - window.linear_cells) * window.resolution_m,
        -(cands[:, 1] - window.linear_cells) * window.resolution_m,
        (cands[:, 0] - window.angular_steps) * window.angular_step_rad,
    ], axis=1)
    w = w / w.sum()
    u = w @ x
    d = x - u
    cov = (d * w[:, None]).T @ d
    return 0.5 * (cov + cov.T) + lattice_variance(window)


@nb.njit(cache=True, nogil=True)
def _volume_moments(vol, threshold, k0, r0, c0, beta):
    """Count, weight sum, weighted mean and second moment of the offsets (k, dr, dc) - (k0, r0, c0)
    (the best candidate: small numbers) over the candidates scoring >= threshold, weights
    exp(beta (S - S_best) / QMAX)."""
    a_n, n, _ = vol.shape
    best = vol[k0, r0, c0]
    count = 0
    sw = 0.0
    m1 = np.zeros(3)
    m2 = np.zeros((3, 3))
    d = np.zeros(3)
    for k in range(a_n):
        for r in range(n):
            for c in range(n):
                v = vol[k, r, c]
                if v < threshold:
                    continue
                count += 1
                w = np.exp(beta * (v - best) / QMAX)
                d[0], d[1], d[2] = k - k0, r - r0, c - c0
                sw += w
                for i in range(3):
                    m1[i] += w * d[i]
                    for j in range(3):
                        m2[i, j] += w * d[i] * d[j]
    return count, sw, m1, m2


def volume_covariance(vol: np.ndarray, best_index, threshold: int, cap: int, window: SearchWindow,
                      beta: float) -> tuple[np.ndarray, bool]:
    """``score_covariance`` of the candidates of an exhaustive volume scoring ``>= threshold``, in one
    pass (no candidate list). ``best_index``: (k, dr, dc) of the best candidate (``best_of_volume``).
    Returns (covariance, complete): not complete beyond ``cap`` candidates."""
    k0, r0, c0 = (int(i) for i in best_index)
    count, sw, m1, m2 = _volume_moments(vol, int(threshold), k0, r0, c0, float(beta))
    if count > cap:
        return uniform_covariance(window), False
    if count == 0:
        return lattice_variance(window), True
    mean = m1 / sw
    c_idx = m2 / sw - np.outer(mean, mean)  # of (k, dr, dc)
    r, a = window.resolution_m, window.angular_step_rad
    to_pose = np.array([[0.0, 0.0, r], [0.0, -r, 0.0], [a, 0.0, 0.0]])  # (k, dr, dc) -> (x, y, theta)
    cov = to_pose @ c_idx @ to_pose.T
    return 0.5 * (cov + cov.T) + lattice_variance(window), True


NEIGHBOURHOOD_START = (4, 8)  # first box: +- cells, +- heading steps around the optimum
NEIGHBOURHOOD_MAX_CANDIDATES = 2_000_000  # a box growing beyond this: the caller collects over the window


def _sub_window(window: SearchWindow, centre: np.ndarray, cells: int, steps: int) -> SearchWindow:
    """A window on ``window``'s lattice around one of its candidates (one level: exhaustive)."""
    return SearchWindow(centre, window.resolution_m, cells, window.angular_step_rad, steps, 1, 0, window.max_range_m)


def neighbourhood_covariance(field, query_points, window: SearchWindow, best_index, threshold: int, beta: float,
                             cap: int, prior_of=None) -> tuple[np.ndarray, bool]:
    """``volume_covariance`` over a box of ``window``'s candidates around the optimum instead of the window.

    The box (``NEIGHBOURHOOD_START``) is scored exhaustively and doubled along
    translation or heading while a candidate above ``threshold`` lies on its
    border (inside the window): a pose-only search plus this costs what the
    optimum's basin costs, not what a wide window's cut does. The result equals
    the whole window's unless candidates above the cut lie apart from the
    basin (a distinct second optimum), which the window's covariance would
    include. ``prior_of(sub_window)``: the ``ScorePrior`` on a box (None: no
    prior). Returns (covariance, complete); not complete when the box outgrows
    ``NEIGHBOURHOOD_MAX_CANDIDATES`` or the window's half-width while the basin
    still reaches its border, or holds more than ``cap`` candidates above the cut.
    """
    k0, r0, c0 = (int(i) for i in best_index)
    lin, ang = window.linear_cells, window.angular_steps
    centre = window.pose(k0 - ang, r0 - lin, c0 - lin)
    cells, steps = min(NEIGHBOURHOOD_START[0], lin), min(NEIGHBOURHOOD_START[1], ang)
    while True:
        sub = _sub_window(window, centre, cells, steps)
        if sub.num_candidates > NEIGHBOURHOOD_MAX_CANDIDATES:
            return uniform_covariance(window), False
        vol = exhaustive_scores(field, discretize(query_points, sub, field), sub).astype(np.int64)
        pen = prior_of(sub) if prior_of is not None else None
        if pen is not None:
            vol -= pen.volume()
        # candidates of the box outside the window are not candidates
        kk = np.arange(-steps, steps + 1) + k0
        rr = np.arange(-cells, cells + 1) + r0
        cc = np.arange(-cells, cells + 1) + c0
        vol[(kk < 0) | (kk > 2 * ang)] = NO_SCORE
        vol[:, (rr < 0) | (rr > 2 * lin)] = NO_SCORE
        vol[:, :, (cc < 0) | (cc > 2 * lin)] = NO_SCORE
        above = vol >= threshold  # border faces outside the window hold no candidates
        grow_t = above[:, [0, -1]].any() or above[:, :, [0, -1]].any()
        grow_a = above[[0, -1]].any()
        if not (grow_t or grow_a):
            break
        # the field's pad holds lookups up to the window's own half-width from a candidate
        if (grow_t and cells >= lin) or (grow_a and steps >= ang):
            return uniform_covariance(window), False
        cells = min(2 * cells, lin) if grow_t else cells
        steps = min(2 * steps, ang) if grow_a else steps
    cov, complete = volume_covariance(vol, (steps, cells, cells), threshold, cap, sub, beta)
    return cov, complete


def uniform_covariance(window: SearchWindow) -> np.ndarray:
    """The covariance of a pose spread uniformly over the whole window ("don't know")."""
    n = window.num_offsets
    r, a = window.resolution_m, window.angular_step_rad
    return np.diag([(n * r) ** 2, (n * r) ** 2, (window.num_angles * a) ** 2]) / 12.0


def to_local_frame(cov: np.ndarray, theta: float) -> np.ndarray:
    """Covariance of (x, y, theta) in the parent frame -> in the frame of a pose with heading theta.

    The metrics' error ``E = inv(T) * T^`` rotates the translation error by
    ``-theta``; to first order ``Sigma_E = J Sigma J^T`` with ``J = diag(R(-theta), 1)``.
    """
    c, s = np.cos(theta), np.sin(theta)
    j = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return j @ cov @ j.T


def calibrate(cov: np.ndarray, scale: float, floor_m: float, floor_deg: float) -> np.ndarray:
    """``scale * cov + diag(floor_m^2, floor_m^2, floor_rad^2)``."""
    f = np.radians(floor_deg)
    return scale * np.asarray(cov) + np.diag([floor_m**2, floor_m**2, f * f])
