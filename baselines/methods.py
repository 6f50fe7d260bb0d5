"""Factories that build each baseline from its config file, for ``configs/benchmark.yaml``.

The comparison names methods as ``"module:callable"``; these callables take
plain keyword arguments (a config path and ``--set``-style overrides) and
return a ``gridodom.evaluation.PairEstimator``.
"""

from __future__ import annotations

from baselines.csm.config import CSMConfig
from gridodom.config import load_config

__all__ = ["csm", "karto", "csm_fused", "csm_coarse_to_fine", "small_gicp", "kiss_icp"]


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


def csm_fused(config: str = "configs/csm.yaml", overrides=(), name: str = "", noise: dict | None = None):
    """The CSM fused with the wheel odometry by their covariances (``baselines.fusion``)."""
    from baselines.fusion import FusedOdometry, OdometryNoise

    inner = csm(config, overrides, name=f"{name or 'csm'}-inner")
    return FusedOdometry(inner, OdometryNoise(**(noise or {})), name=name)


def small_gicp(name: str = "", **options):
    """The small_gicp peer (extra ``peers``) with ``SmallGICPConfig`` options."""
    from baselines.peers.icp import SmallGICPConfig, SmallGICPOdometry

    return SmallGICPOdometry(SmallGICPConfig(**options), name=name)


def kiss_icp(name: str = "", **options):
    """The KISS-ICP peer (extra ``peers``) with ``KissICPConfig`` options."""
    from baselines.peers.icp import KissICPConfig, KissICPOdometry

    return KissICPOdometry(KissICPConfig(**options), name=name)


def csm_coarse_to_fine(config: str = "configs/csm.yaml", coarse_overrides=(), fine_overrides=(), name: str = ""):
    """``CoarseToFineCSM``: the matcher of ``config`` with ``coarse_overrides`` (e.g. a wide window and a larger
    ``sigma_m``) centring it with ``fine_overrides`` (e.g. a small window)."""
    from baselines.csm.odometry import CoarseToFineCSM

    return CoarseToFineCSM(_config(config, coarse_overrides).matcher, _config(config, fine_overrides).matcher,
                           name=name or "csm-coarse-to-fine")
