"""Sequence odometry from the correlative matcher: a ``gridodom.evaluation.PairEstimator``.

Each pair (prev, cur) is matched with the previous scan as the reference, so
the estimate is ``T^ = inv(P_prev) * P_cur``. The default is pure
scan-to-scan with the window centred on zero motion; with
``use_odometry_prior`` the window is centred on the odometry increment (only
where the sequence has odometry).
"""

from __future__ import annotations

import numpy as np

from baselines.csm.config import MatcherConfig
from baselines.csm.matcher import Match, match
from gridodom import se2
from gridodom.evaluation import Estimates
from gridodom.scan import Sequence

__all__ = ["CSMOdometry", "CoarseToFineCSM"]


class CSMOdometry:
    """``CSMOdometry(config).estimate(seq, prev, cur) -> Estimates``; ``name`` is csm-bnb / csm-exhaustive."""

    def __init__(self, config: MatcherConfig | None = None):
        self.config = config or MatcherConfig()
        self.name = self.config.name
        self.last_matches: list[Match] = []  # the Match objects of the last estimate() call

    def initial_guess(self, seq: Sequence, i: int, j: int) -> np.ndarray | None:
        if self.config.use_odometry_prior and seq.odometry is not None:
            return se2.relative(seq.odometry[i], seq.odometry[j])
        return None

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        poses = np.zeros((len(prev), 3))
        cov = np.zeros((len(prev), 3, 3))
        ok = np.zeros(len(prev), bool)
        self.last_matches = []
        for n, (i, j) in enumerate(zip(prev, cur)):
            m = match(seq.scan(int(i)), seq.scan(int(j)), self.initial_guess(seq, int(i), int(j)), self.config)
            poses[n], cov[n], ok[n] = m.pose, m.covariance, m.ok
            self.last_matches.append(m)
        return Estimates(poses, cov, ok)


class CoarseToFineCSM:
    """Two matches per pair: ``coarse`` (a wide window on a blurred likelihood field: it finds the basin of a
    large motion) centres ``fine`` (a small window on the sharp field: it gives the pose and covariance).

    A pair whose fine match fails keeps the coarse one; a failed coarse match is a failed pair.
    """

    def __init__(self, coarse: MatcherConfig, fine: MatcherConfig, name: str = "csm-coarse-to-fine"):
        self.coarse = CSMOdometry(coarse)
        self.fine = fine
        self.name = name

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        first = self.coarse.estimate(seq, prev, cur)
        poses, cov, ok = first.poses.copy(), first.cov.copy(), first.ok.copy()
        for n, (i, j) in enumerate(zip(np.asarray(prev), np.asarray(cur))):
            if not ok[n]:
                continue
            m = match(seq.scan(int(i)), seq.scan(int(j)), first.poses[n], self.fine)
            if m.ok:
                poses[n], cov[n] = m.pose, m.covariance
        return Estimates(poses, cov, ok)
