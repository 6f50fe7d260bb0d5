"""The correlative scan matcher baseline (Olson 2009), exhaustive and exact branch and bound.

``match(reference, query, init=None, config) -> Match`` aligns two scans;
``CSMOdometry(config)`` runs it over a sequence as a
``gridodom.evaluation.PairEstimator``; ``python -m baselines.csm`` evaluates
and benchmarks it.
"""

from baselines.csm.config import CSMConfig, MatcherConfig
from baselines.csm.matcher import Match, match
from baselines.csm.odometry import CoarseToFineCSM, CSMOdometry

__all__ = ["CSMConfig", "MatcherConfig", "Match", "match", "CSMOdometry", "CoarseToFineCSM"]
