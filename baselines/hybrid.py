"""Hybrid odometry: the network proposes, a small exact correlative search decides.

Steps, per pair of scans:

1. the network (any ``gridodom.odometer.NetworkEstimator``, batched) gives a
   relative pose ``T_net`` and a covariance ``Sigma_net``;
2. a search window is sized from ``Sigma_net``: ``+- k sigma`` in x / y and in
   heading, clipped to ``[min, max]`` (a few cells and a few degrees);
3. the exact branch-and-bound correlative matcher (``baselines.csm``) searches
   that window centred on ``T_net`` and refines the best pose sub-cell;
4. when the matcher fails (too few points, no overlap) the network's
   estimate and covariance are kept, so a step is only lost if both fail.

The window is much smaller than the full-window CSM's, so the exact search is
many times cheaper, while the final pose is the matcher's (sub-cell accurate).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.csm.config import CSMConfig, MatcherConfig
from baselines.csm.matcher import match
from gridodom.config import load_config
from gridodom.evaluation import Estimates
from gridodom.scan import Sequence

__all__ = ["HybridOdometry", "hybrid_from_checkpoint"]


class HybridOdometry:
    """``PairEstimator``: network estimate + covariance centre a small exact CSM window."""

    def __init__(self, network, matcher: MatcherConfig | None = None, sigmas: float = 4.0,
                 min_window_m: float = 0.06, max_window_m: float = 0.3,
                 min_window_deg: float = 1.5, max_window_deg: float = 8.0, name: str = "hybrid"):
        if not (sigmas > 0 and 0 < min_window_m <= max_window_m and 0 < min_window_deg <= max_window_deg):
            raise ValueError("HybridOdometry: need sigmas > 0 and 0 < min <= max for both windows")
        self.network = network
        self.matcher = matcher or MatcherConfig()
        self.sigmas = float(sigmas)
        self.min_window_m, self.max_window_m = float(min_window_m), float(max_window_m)
        self.min_window_deg, self.max_window_deg = float(min_window_deg), float(max_window_deg)
        self.name = name
        self.num_parameters = getattr(network, "num_parameters", None)
        self.fallbacks = 0  # pairs where the matcher failed and the network's estimate was kept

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

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        net = self.network.estimate(seq, prev, cur)
        poses = net.poses.copy()
        cov = net.cov.copy() if net.cov is not None else np.full((len(prev), 3, 3), np.nan)
        ok = net.ok.copy()
        for n, (i, j) in enumerate(zip(prev, cur)):
            init = net.poses[n] if net.ok[n] else np.zeros(3)
            lin, ang = self.window(cov[n])
            cfg = dataclasses.replace(self.matcher, linear_window_m=lin, angular_window_deg=ang)
            m = match(seq.scan(int(i)), seq.scan(int(j)), init, cfg)
            if m.ok:
                poses[n], cov[n], ok[n] = m.pose, m.covariance, True
            else:
                self.fallbacks += 1
        return Estimates(poses, cov, ok)


def hybrid_from_checkpoint(checkpoint, csm_config: str = "configs/csm.yaml", overrides=(),
                           precision: str = "auto", **kw) -> HybridOdometry:
    """Factory for the comparison config: a network checkpoint plus the CSM's matcher config."""
    from gridodom.odometer import NetworkEstimator

    network = NetworkEstimator.from_checkpoint(checkpoint, precision=precision)
    cfg = load_config(CSMConfig, csm_config if csm_config else None, list(overrides))
    return HybridOdometry(network, dataclasses.replace(cfg.matcher, method="bnb"), **kw)
