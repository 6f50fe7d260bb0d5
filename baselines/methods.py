"""Factories that build each baseline from its config file, for ``configs/benchmark.yaml``.

The comparison names methods as ``"module:callable"``; these callables take
plain keyword arguments (a config path and ``--set``-style overrides) and
return a ``gridodom.evaluation.PairEstimator``.
"""

from __future__ import annotations

from baselines.csm.config import CSMConfig
from gridodom.config import load_config

__all__ = ["csm", "karto"]


def _config(config: str, overrides) -> CSMConfig:
    return load_config(CSMConfig, config or None, list(overrides))


def csm(config: str = "configs/csm.yaml", overrides=(), name: str = ""):
    """The correlative scan matcher with ``config`` plus overrides (e.g. ``matcher.method=exhaustive``)."""
    from baselines.csm.odometry import CSMOdometry

    est = CSMOdometry(_config(config, overrides).matcher)
    if name:
        est.name = name
    return est


def karto(config: str = "configs/csm.yaml", overrides=(), name: str = ""):
    """The Karto peer (extra ``peers``); ImportError when karto-scanmatcher is not installed."""
    from baselines.peers.karto import KartoOdometry, karto_available

    if not karto_available():
        raise ImportError("karto-scanmatcher is not installed (pip install -e '.[peers]')")
    est = KartoOdometry(_config(config, overrides).karto)
    if name:
        est.name = name
    return est
