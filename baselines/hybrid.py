"""Hybrid odometry: the network proposes, a small exact correlative search decides.

Steps, per pair of scans:

1. the network (any ``gridodom.odometer.NetworkEstimator``, batched) gives a
   relative pose ``T_net`` and a covariance ``Sigma_net``;
2. a search window is sized from ``Sigma_net``: ``+- k sigma`` in x / y and in
   heading, clipped to ``[min, max]`` (a few cells and a few degrees), and
   centred on ``T_net`` snapped to the full search's lattice (cells of the
   resolution, heading steps of the same auto step), so that its candidates
   are a subset of the full-window CSM's: where the full search's optimum lies
   inside the small window, both return the same pose;
3. the exact branch-and-bound correlative matcher (``baselines.csm``) searches
   that window centred on ``T_net`` and refines the best pose sub-cell;
4. when the best candidate lies on the border of that window, the true
   optimum may lie outside it (the network was further off than its
   covariance said, e.g. on real data it never saw): the pair is matched
   again with the full CSM window (``escalate``), so the hybrid never does
   worse than the full search on such pairs; likewise when the best mean
   likelihood is far below that of the sequence's recent pairs
   (``escalate_score_factor`` of their running median): the window then holds
   only a poor local optimum (measured on freiburg-079: the two worst steps of
   the hybrid were such pairs, ratio 0.23 against a median of 0.73);
5. when the matcher fails (too few points, no overlap) the network's
   estimate and covariance are kept, so a step is only lost if both fail.

The window is much smaller than the full-window CSM's, so the exact search is
many times cheaper, while the final pose is the matcher's (sub-cell accurate).
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np

from baselines.csm.config import CSMConfig, MatcherConfig
from baselines.csm.matcher import match, scan_points, window_of
from gridodom.config import load_config
from gridodom.evaluation import Estimates
from gridodom.scan import Sequence

__all__ = ["HybridOdometry", "hybrid_from_checkpoint", "on_border"]


class HybridOdometry:
    """``PairEstimator``: network estimate + covariance centre a small exact CSM window."""

    def __init__(self, network, matcher: MatcherConfig | None = None, sigmas: float = 4.0,
                 min_window_m: float = 0.06, max_window_m: float = 0.3,
                 min_window_deg: float = 1.5, max_window_deg: float = 8.0, name: str = "hybrid",
                 escalate: bool = True, small_method: str = "exhaustive",
                 escalate_score_factor: float = 0.6, score_history: int = 50):
        if not (sigmas > 0 and 0 < min_window_m <= max_window_m and 0 < min_window_deg <= max_window_deg):
            raise ValueError("HybridOdometry: need sigmas > 0 and 0 < min <= max for both windows")
        self.network = network
        self.matcher = matcher or MatcherConfig()
        self.sigmas = float(sigmas)
        self.min_window_m, self.max_window_m = float(min_window_m), float(max_window_m)
        self.min_window_deg, self.max_window_deg = float(min_window_deg), float(max_window_deg)
        self.name = name
        self.num_parameters = getattr(network, "num_parameters", None)
        if small_method not in ("exhaustive", "bnb"):
            raise ValueError(f"HybridOdometry: small_method must be exhaustive or bnb, got {small_method!r}")
        self.small_method = small_method
        self.escalate = bool(escalate)
        if not (0 <= escalate_score_factor < 1 and score_history >= 1):
            raise ValueError("HybridOdometry: need 0 <= escalate_score_factor < 1 and score_history >= 1")
        self.escalate_score_factor = float(escalate_score_factor)
        self._scores: deque = deque(maxlen=int(score_history))  # recent accepted small-window scores
        self._sequence = None  # the sequence the scores belong to
        self.fallbacks = 0  # pairs where the matcher failed and the network's estimate was kept
        self.escalations = 0  # pairs matched again with the full window (border or poor score)
        self.score_escalations = 0  # of which for a poor score
        self.pairs = 0

    def window(self, cov: np.ndarray) -> tuple[float, float]:
        """(linear_window_m, angular_window_deg) for a network covariance (3, 3)."""
        if not np.all(np.isfinite(cov)):
            return self.max_window_m, self.max_window_deg
        # the window is axis-aligned: bound it by the largest positional standard deviation
        sxy = float(np.sqrt(max(np.linalg.eigvalsh(0.5 * (cov[:2, :2] + cov[:2, :2].T)).max(), 0.0)))
        sth = float(np.degrees(np.sqrt(max(cov[2, 2], 0.0))))
        lin = float(np.clip(self.sigmas * sxy, self.min_window_m, self.max_window_m))
        ang = float(np.clip(self.sigmas * sth, self.min_window_deg, self.max_window_deg))
        return lin, ang

    def snap(self, init: np.ndarray, query) -> np.ndarray:
        """``init`` rounded to the full search's lattice (zero-motion centred) for this query scan."""
        cfg = self.matcher
        step = window_of(scan_points(query, cfg, query=True), cfg).angular_step_rad  # the full search's
        res = cfg.resolution_m
        return np.array([np.round(init[0] / res) * res, np.round(init[1] / res) * res,
                         np.round(init[2] / step) * step])

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        net = self.network.estimate(seq, prev, cur)
        poses = net.poses.copy()
        cov = net.cov.copy() if net.cov is not None else np.full((len(prev), 3, 3), np.nan)
        ok = net.ok.copy()
        if seq.name != self._sequence:
            self._sequence = seq.name
            self._scores.clear()
        for n, (i, j) in enumerate(zip(prev, cur)):
            init = net.poses[n] if net.ok[n] else np.zeros(3)
            lin, ang = self.window(cov[n])
            # a few thousand candidates: the exhaustive kernel beats branch and bound's max-pooled
            # levels (measured: 0.9 ms to build them, against ~0.1 ms to score every candidate)
            cfg = dataclasses.replace(self.matcher, linear_window_m=lin, angular_window_deg=ang,
                                      method=self.small_method)
            ref, qry = seq.scan(int(i)), seq.scan(int(j))
            m = match(ref, qry, self.snap(init, qry), cfg)
            self.pairs += 1
            if self.escalate and m.ok and (on_border(m) or self._poor(m.score)):
                self.escalations += 1
                self.score_escalations += not on_border(m)
                m = match(ref, qry, None, self.matcher)  # the full CSM window, around zero motion
            elif m.ok:
                self._scores.append(m.score)
            if m.ok:
                poses[n], cov[n], ok[n] = m.pose, m.covariance, True
            else:
                self.fallbacks += 1
        return Estimates(poses, cov, ok)

    def reset_counts(self) -> None:
        """Zero the counters (``gridodom.compare`` does before each benchmark)."""
        self.pairs = self.fallbacks = self.escalations = self.score_escalations = 0

    def counts_note(self) -> str:
        """The counters in words, for the comparison tables."""
        return (f"{self.escalations} of {self.pairs} pairs re-matched with the full window "
                f"({self.escalations - self.score_escalations} best on the small window's border, "
                f"{self.score_escalations} poor score), {self.fallbacks} kept the network's estimate")

    def _poor(self, score: float) -> bool:
        """A best mean likelihood below ``escalate_score_factor`` x the median of the recent pairs'."""
        if self.escalate_score_factor <= 0 or len(self._scores) < min(10, self._scores.maxlen):
            return False
        return score < self.escalate_score_factor * float(np.median(self._scores))


def on_border(m) -> bool:
    """True when the best lattice candidate of a match lies on a face of its search window."""
    w = m.window
    k, r, c = m.lattice_index
    lin, ang = w.linear_cells, w.angular_steps
    return bool(r in (0, 2 * lin) or c in (0, 2 * lin) or (ang > 0 and k in (0, 2 * ang)))


def hybrid_from_checkpoint(checkpoint, csm_config: str = "configs/csm.yaml", overrides=(),
                           precision: str = "auto", **kw) -> HybridOdometry:
    """Factory for the comparison config: a network checkpoint plus the CSM's matcher config."""
    from gridodom.odometer import NetworkEstimator

    network = NetworkEstimator.from_checkpoint(checkpoint, precision=precision)
    cfg = load_config(CSMConfig, csm_config if csm_config else None, list(overrides))
    return HybridOdometry(network, dataclasses.replace(cfg.matcher, method="bnb"), **kw)
