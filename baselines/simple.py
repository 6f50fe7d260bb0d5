"""The two floor baselines of every comparison: zero motion and raw odometry.

Zero motion says how much the robot moves at all (any method must beat it);
raw odometry says what a wheel-odometry prior alone would give, where the data
carry an honest one (``Sequence.odometry``).
"""

from __future__ import annotations

import numpy as np

from gridodom import se2
from gridodom.evaluation import Estimates
from gridodom.scan import Sequence

__all__ = ["ZeroMotion", "RawOdometry"]


class ZeroMotion:
    """Estimates no motion between any two scans; no covariance."""

    name = "zero-motion"

    def estimate(self, seq: Sequence, prev: np.ndarray, cur: np.ndarray) -> Estimates:
        return Estimates(np.zeros((len(prev), 3)))


class RawOdometry:
    """The odometry increment ``inv(O_prev) * O_cur``; all pairs fail without odometry."""

    name = "raw-odometry"

    def estimate(self, seq: Sequence, prev: np.ndarray, cur: np.ndarray) -> Estimates:
        if seq.odometry is None:
            return Estimates(np.zeros((len(prev), 3)), ok=np.zeros(len(prev), bool))
        return Estimates(se2.relative(seq.odometry[prev], seq.odometry[cur]))
