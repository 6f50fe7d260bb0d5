"""``match(reference, query, init, config) -> Match``: one correlative scan match.

Olson, "Real-time correlative scan matching", ICRA 2009. Steps:
1. points of both scans (range limits, query decimation); too few: failed match;
2. the search window around ``init`` (default: zero motion, no prior);
3. the reference's likelihood field (``lookup``) and, for branch and bound,
   its max-pooled levels (``search.box_max``);
4. the query discretised per heading; the best lattice candidate by exhaustive
   search or by exact branch and bound (``search``);
5. a best mean likelihood below ``min_score_ratio``: failed (no overlap);
6. the covariance from the score distribution (``covariance``);
7. optional sub-cell refinement (``refine``).

The returned pose is the query's pose in the reference frame (docs/design.md:
a query point ``p`` maps into the reference frame as ``R(theta) p + t``).
Bad shapes raise ValidationError; bad *data* (empty scans, no overlap) gives
``Match.ok = False`` with a finite pose and covariance, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from baselines.csm import covariance as cv
from baselines.csm.config import MatcherConfig
from baselines.csm.lookup import QMAX, build_likelihood_field
from baselines.csm.refine import refine_pose
from baselines.csm.search import (
    SearchWindow,
    best_of_volume,
    box_max,
    branch_and_bound,
    discretize,
    exhaustive_scores,
    heading_step,
    score_prior,
    search_window,
)
from gridodom import se2
from gridodom.errors import ValidationError
from gridodom.scan import Scan

__all__ = ["Match", "PosePrior", "match", "match_points", "scan_points", "window_of", "lattice_step", "on_border",
           "MAX_QUERY_POINTS"]

MAX_QUERY_POINTS = 65_000  # QMAX * points must fit the int32 score


@dataclass(frozen=True)
class Match:
    """Result of one match; ``pose`` and ``covariance`` are always finite."""

    pose: np.ndarray  # (3,) query pose in the reference frame (refined if enabled)
    covariance: np.ndarray  # (3, 3) in the frame of ``pose`` (error E = inv(T) * T^)
    score: float  # best mean likelihood per query point, in [0, 1]
    ok: bool
    reason: str = ""  # why ok is False
    lattice_pose: np.ndarray = field(default_factory=lambda: np.zeros(3))  # best lattice candidate
    lattice_index: tuple[int, int, int] = (0, 0, 0)  # (k, dr, dc) shifted indices
    lattice_score: int = -1  # integer score (units of 1 / QMAX points)
    refined: bool = False
    num_points: int = 0  # query points used
    candidates: int = 0  # lattice candidates in the window
    evaluated: int = 0  # candidate (or bound) scores computed
    window: SearchWindow | None = None


@dataclass(frozen=True)
class PosePrior:
    """A Gaussian prior on the relative pose (e.g. the odometry increment and its noise): the matcher then
    maximises score x prior, exactly (``search.ScorePrior``); the covariance is the posterior's."""

    mean: np.ndarray  # (3,) relative pose
    std_m: float  # per axis, x and y
    std_rad: float


def _prior_on(prior: PosePrior | None, cfg: MatcherConfig):
    """``window -> ScorePrior`` of ``prior`` on any window of the search (None without a prior)."""
    if prior is None:
        return None
    return lambda w: score_prior(w, prior.mean, prior.std_m, prior.std_rad, cfg.points_per_nat,
                                 cfg.prior_outlier_weight)


def _as_points(x, name: str) -> np.ndarray:
    if isinstance(x, Scan):
        return x.points()
    p = np.asarray(x, np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValidationError(f"match: {name} must be a Scan or an (M, 2) point array, got shape {p.shape}")
    return p[np.all(np.isfinite(p), axis=1)]


def scan_points(x, config: MatcherConfig, query: bool, name: str = "scan") -> np.ndarray:
    """Valid points (M, 2) after the range limits and, for the query, the decimation."""
    p = _as_points(x, name)
    r = np.hypot(p[:, 0], p[:, 1])
    keep = r >= config.min_range_m
    if config.max_range_m > 0:
        keep &= r <= config.max_range_m
    p = p[keep]
    if query:
        if config.beam_stride > 1:
            p = p[:: config.beam_stride]
        if config.voxel_m > 0 and len(p):
            keys = np.floor(p / config.voxel_m).astype(np.int64)
            _, first = np.unique(keys, axis=0, return_index=True)
            p = p[np.sort(first)]  # the first point of each voxel, in scan order
    return np.ascontiguousarray(p)


def window_of(query_points, config: MatcherConfig, init=None, size=None) -> SearchWindow:
    """The search window ``match`` uses for ``config`` around ``init`` (None: zero motion).

    ``size``: (linear_window_m, angular_window_deg) in place of the config's, or
    (linear_window_m, angular_window_deg, angular_step_deg) to set the heading step too.
    """
    cfg = config
    lin, ang, step = (cfg.linear_window_m, cfg.angular_window_deg, cfg.angular_step_deg)
    if size is not None:
        lin, ang, step = (*size, step) if len(size) == 2 else size
    # the exhaustive search needs no branch-and-bound blocks: one level, a pad of only the window
    depth, levels = (1, 0) if cfg.method == "exhaustive" else (cfg.bnb_depth, cfg.bnb_angular_levels)
    return search_window(query_points, cfg.resolution_m, float(lin), float(ang), float(step), init, depth, levels)


def lattice_step(query_points, config: MatcherConfig) -> float:
    """The heading step (rad) of ``config``'s search lattice for prepared query points (``scan_points``)."""
    return heading_step(query_points, config.resolution_m, config.angular_step_deg)


def _failed(reason: str, init, window: SearchWindow | None, n: int = 0, score=0.0, **kw) -> Match:
    """A failed match: the initial guess, with the whole window's covariance."""
    cov = cv.uniform_covariance(window) if window is not None else np.diag([1.0, 1.0, 1.0])
    return Match(pose=np.array(init, np.float64), covariance=cov, score=float(score), ok=False,
                 reason=reason, lattice_pose=np.array(init, np.float64), num_points=n,
                 window=window, **kw)


def match(reference, query, init=None, config: MatcherConfig | None = None, prior: PosePrior | None = None,
          covariance: bool = True, seed=None) -> Match:
    """Match ``query`` against ``reference`` (Scans or (M, 2) points in their robot frames).

    ``init`` (3,) centres the search window (e.g. an odometry increment); None
    means zero motion. ``prior``: score x prior is maximised instead of the score. Returns the
    query's pose in the reference frame. ``covariance=False``, ``seed``: as in ``match_points``.
    """
    cfg = config or MatcherConfig()
    ref = scan_points(reference, cfg, query=False, name="reference")
    qry = scan_points(query, cfg, query=True, name="query")
    return match_points(ref, qry, init, cfg, prior=prior, covariance=covariance, seed=seed)


def match_points(ref: np.ndarray, qry: np.ndarray, init=None, config: MatcherConfig | None = None,
                 size=None, prior: PosePrior | None = None, covariance: bool = True, seed=None) -> Match:
    """``match`` on prepared points: ``scan_points`` of the reference and of the query.

    ``size``: the window's (linear_window_m, angular_window_deg[, angular_step_deg])
    in place of the config's (the hybrid sizes one per pair; ``window_of``).
    ``covariance=False``: the same pose, without the covariance's search (the window's uniform
    covariance stands in): for a match that only centres another one (``CoarseToFineCSM``'s coarse
    stage), where that search can cost as much as the match.
    ``seed``: a pose (3,) believed near the optimum (another search's answer): the branch and bound scores its
    lattice node first and prunes against it, so the same match costs less (``branch_and_bound``); ignored by the
    exhaustive search and where it lies outside the window.
    """
    cfg = config or MatcherConfig()
    init = np.zeros(3) if init is None else se2.as_pose(init, "match: init").reshape(3).copy()
    if not np.all(np.isfinite(init)):
        raise ValidationError(f"match: init must be finite, got {init}")
    if len(qry) > MAX_QUERY_POINTS:
        raise ValidationError(f"match: query has {len(qry)} points (> {MAX_QUERY_POINTS}); decimate it "
                              "(voxel_m or beam_stride)")
    window = window_of(qry, cfg, init, size)
    if len(ref) < cfg.min_points or len(qry) < cfg.min_points:
        return _failed(f"too few points (reference {len(ref)}, query {len(qry)}; need {cfg.min_points})",
                       init, window, len(qry), candidates=window.num_candidates)
    fld = build_likelihood_field(ref, cfg.resolution_m, cfg.sigma_m, window.pad_cells,
                                 cfg.kernel_cutoff_sigmas, cfg.segment_max_gap_m)
    vol = leaves = None
    complete = False  # whether leaves holds every candidate above the covariance's cut
    drop = cv.score_drop(cfg.covariance_beta, cfg.covariance_truncation)  # the covariance's cut
    basin = cfg.covariance_search == "neighbourhood" or not covariance  # no leaves to collect in the search
    prior_of = _prior_on(prior, cfg)
    pen = prior_of(window) if prior_of is not None else None
    if cfg.method == "exhaustive":
        vol = exhaustive_scores(fld, discretize(qry, window, fld), window)
        if pen is not None:
            vol = vol.astype(np.int64) - pen.volume()
        best, idx = best_of_volume(vol)
        evaluated = window.num_candidates
    else:
        pyr = box_max(fld, window, reuse=True)  # used up below, before any other match
        best, idx, evaluated, leaves, complete = branch_and_bound(
            pyr, qry, window, fld, -1 if basin else drop, cfg.covariance_max_candidates, prior=pen,
            seed=None if seed is None else window.index_of(seed))
    best_score = best + (pen.penalty(idx) if pen is not None else 0)  # the likelihood part of the objective
    ratio = best_score / (QMAX * len(qry)) if best_score > 0 else 0.0
    k, dr, dc = idx[0] - window.angular_steps, idx[1] - window.linear_cells, idx[2] - window.linear_cells
    lattice = window.pose(k, dr, dc)
    if ratio < cfg.min_score_ratio:
        return _failed(f"no overlap: best mean likelihood {ratio:.3f} < {cfg.min_score_ratio}", init, window,
                       len(qry), ratio, lattice_index=idx, lattice_score=best_score,
                       candidates=window.num_candidates, evaluated=evaluated)
    if not covariance:
        cov = cv.uniform_covariance(window)
    elif vol is not None:
        cov, _ = cv.volume_covariance(vol, idx, best - drop, cfg.covariance_max_candidates, window,
                                      cfg.covariance_beta)
    elif cfg.covariance_search == "neighbourhood":
        cov, ok = cv.neighbourhood_covariance(fld, qry, window, idx, best - drop, cfg.covariance_beta,
                                              cfg.covariance_max_candidates, prior_of)
        if not ok:  # the basin is too large for a box: collect over the window after all
            _, _, _, leaves, ok = branch_and_bound(pyr, qry, window, fld, drop, cfg.covariance_max_candidates,
                                                   prior=pen)
            cov = cv.score_covariance(leaves, window, cfg.covariance_beta) if ok else cv.uniform_covariance(window)
    else:
        cov = cv.score_covariance(leaves, window, cfg.covariance_beta) if complete else cv.uniform_covariance(window)

    pose, refined = lattice, False
    if cfg.refine:
        rp = None
        if prior is not None and cfg.refine_with_prior:
            # minimising sum (1 - f)^2, a score point is worth about 2 (1 - f) of cost near the optimum
            weight = 2.0 * max(1.0 - ratio, 0.05) * cfg.points_per_nat
            rp = (prior.mean, prior.std_m, prior.std_rad, weight, cfg.prior_outlier_weight)
        pose, refined = refine_pose(fld, qry, lattice, 1.5 * window.resolution_m,
                                    1.5 * window.angular_step_rad, prior=rp)
    pose = pose.copy()
    pose[2] = float(se2.wrap_angle(pose[2]))
    cov = cv.calibrate(cv.to_local_frame(cov, pose[2]), cfg.covariance_scale, cfg.covariance_floor_m,
                       cfg.covariance_floor_deg)
    return Match(pose=pose, covariance=cov, score=float(ratio), ok=True, lattice_pose=lattice,
                 lattice_index=idx, lattice_score=int(best_score), refined=refined, num_points=len(qry),
                 candidates=window.num_candidates, evaluated=int(evaluated), window=window)


def on_border(m) -> bool:
    """True when the best lattice candidate of a match lies on a face of its search window."""
    w = m.window
    k, r, c = m.lattice_index
    lin, ang = w.linear_cells, w.angular_steps
    return bool(r in (0, 2 * lin) or c in (0, 2 * lin) or (ang > 0 and k in (0, 2 * ang)))
