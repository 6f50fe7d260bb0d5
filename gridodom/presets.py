"""Named settings that ``gridodom odometry`` and the benchmark rows share, defined once.

A matcher preset is a list of ``--set``-style overrides of the matcher's config (``configs/csm.yaml``); a
network preset is a set of ``NetworkEstimator`` search keywords (fields of ``gridodom.search.SearchOptions``, in
its ``to_dict`` language, as the YAML rows write them); a hybrid preset the ``HybridOdometry``
keywords of a regime. ``configs/benchmark.yaml`` names them (``preset: keyframe-search``) instead of copying
their values, and ``gridodom odometry`` runs the same ones; the reasons for each value, and what they were
chosen on, are in results/universal-network/README.md and results/hybrid-short-steps/README.md.
"""

from __future__ import annotations

import math

from gridodom.errors import ConfigError
from gridodom.search import SEARCH_AGREE_WEIGHT

__all__ = ["CSM_CONFIG", "SPARSE_INTERVAL_S", "SEARCH_AGREE_WEIGHT", "MATCHER_PRESETS", "NETWORK_PRESETS",
           "HYBRID_PRESETS", "KEYFRAME_SEARCH", "KEYFRAME_STARTS_DEG", "matcher_preset", "network_preset",
           "hybrid_preset"]

CSM_CONFIG = "configs/csm.yaml"
SPARSE_INTERVAL_S = 0.5  # median scan interval above which a log is taken for a keyframe log

_ODOM_WINDOW = ["matcher.use_odometry_prior=true", "matcher.linear_window_m=0.5", "matcher.angular_window_deg=20.0"]
MATCHER_PRESETS: dict[str, list[str]] = {
    # the 10 Hz window around zero motion: configs/csm.yaml as it is
    "csm": [],
    # the window centred on the wheel-odometry increment
    "csm-odom": _ODOM_WINDOW,
    # ... and the increment as a prior in the score (Olson's p(z | x) p(x | u)), a flat share for slips
    "csm-odom-prior": [*_ODOM_WINDOW, "matcher.score_prior=odometry", "matcher.covariance_beta=0.3",
                       "matcher.prior_outlier_weight=0.3"],
    # the window on the odometry, fused with it afterwards: beta 0.3 keeps the covariance informative
    "fused": [*_ODOM_WINDOW, "matcher.covariance_beta=0.3"],
    # keyframe logs, coarse to fine: a wide window on a blurred field centres a small one on a sharper field
    "wide-coarse": ["matcher.linear_window_m=2.0", "matcher.angular_window_deg=45.0", "matcher.resolution_m=0.1",
                    "matcher.angular_step_deg=1.0", "matcher.sigma_m=0.3", "matcher.covariance_beta=0.3",
                    "matcher.refine=false", "matcher.covariance_search=neighbourhood"],
    # (its ~15,000 candidates searched exhaustively: the same pose and covariance as branch and bound's, whose
    # max-pooled levels of the whole field cost more than scoring them all; results/cost)
    "wide-fine": ["matcher.linear_window_m=0.2", "matcher.angular_window_deg=5.0", "matcher.resolution_m=0.05",
                  "matcher.sigma_m=0.1", "matcher.covariance_beta=0.3", "matcher.method=exhaustive"],
}

# Keyframe logs (steps of ~1 m / 20-80 deg): the network searches from these starts (dx m, dy m, dtheta deg): a
# robot that drives forwards, turns while driving, or turns in place; along a bare corridor it holds whatever start
# it is given, so the starts span the step. The shipped coarse network (cheaper per pass) runs 2 passes
# from every start (each re-draws scan 2 through the estimate so far); only the 3 answers in distinct basins that
# the scans and its covariance like best go on, to 1 pass of the network itself and a backward pass of the coarse
# one that checks it; the previous step's answer is one more start, and every answer scores `motion_weight` more
# per metre it lies from that answer (a robot's step changes little from one keyframe to the next). So the network
# itself runs one pass per kept answer, where its own screen ran 4 passes and 2 backward from each (chosen on intel:
# results/cost). No keyframe matches: the steps are about as long as their reach.
KEYFRAME_STARTS_DEG = ((0.0, 0.0, 0.0), (0.7, 0.0, 0.0), (0.7, 0.0, -35.0), (0.7, 0.0, 35.0), (0.0, 0.0, -35.0),
                       (0.0, 0.0, 35.0), (0.0, 0.0, -70.0), (0.0, 0.0, 70.0), (1.05, 0.0, 0.0), (1.4, 0.0, 0.0))
_KEYFRAME_STARTS = [(x, y, math.radians(t)) for x, y, t in KEYFRAME_STARTS_DEG]
COARSE_PROPOSER = "pretrained-coarse"
KEYFRAME_SEARCH: dict = {
    "passes": 1, "check_passes": 1, "agree_weight": SEARCH_AGREE_WEIGHT, "motion_start": True, "motion_weight": 5.0,
    "screen_keep": 3, "keyframe_m": 0.0, "starts": _KEYFRAME_STARTS,
    "proposer": COARSE_PROPOSER, "proposer_passes": 2, "proposer_keyframe_passes": 0, "proposer_checks": True,
}
NETWORK_PRESETS: dict[str, dict] = {
    "stream": {},  # the checkpoint's own setting (10 Hz streams)
    "keyframe-search": KEYFRAME_SEARCH,
}

# keyframe logs: escalations go to the wide coarse-to-fine matcher; a step shorter than 0.85 x the recent median in
# translation and heading is re-matched by it (the corridor alias near zero motion); where the network's covariance
# opens the small window to >= 0.2 m, the wide matcher matches the pair too and the answer more scan points agree
# under stays; the wide matches of those two kinds search the headings within the wide fine stage's reach (+-5 deg) of
# the answer so far first (where the wide matcher fixes such a step its answer barely turns: results/cost)
_KEYFRAME_HYBRID = {"fallback_coarse": MATCHER_PRESETS["wide-coarse"], "fallback_fine": MATCHER_PRESETS["wide-fine"],
                    "escalate_short_factor": 0.85, "arbitrate_window_m": 0.2, "fallback_turn_deg": 5.0}
# both keyframe hybrids of the shipped networks: two starts (zero motion and 0.7 m ahead), each turned by the pair's two
# best heading proposals; the small window capped at 0.15 m / 5 deg, and where the network's covariance reaches that
# cap the wide matcher matches the pair too
_KEYFRAME_TWO_STARTS = {**_KEYFRAME_HYBRID, "check_passes": 1, "starts": [(0.0, 0.0, 0.0), (0.7, 0.0, 0.0)],
                        "heading_proposals": 2, "screen_keep": 1, "arbitrate_window_m": 0.15, "max_window_m": 0.15,
                        "max_window_deg": 5.0}
HYBRID_PRESETS: dict[str, dict] = {
    # 10 Hz streams: one pass of the network, and a small window that searches every heading of the full window's
    # lattice, so that its answer is the full window's wherever that lies inside it (and the network's proposal,
    # pass for pass, moves it no more); chosen on the val splits: results/cost
    "stream": {"passes": 1, "angular_step_factor": 1},
    # the shipped network's (``pretrained``): the coarse network makes one pass from each of the four starts, the
    # network one pass from the answer the scans and covariance like best, the coarse one its backward check (one
    # universal and five coarse passes a pair; chosen on intel, aces held out: results/cost)
    "keyframe-wide": {**_KEYFRAME_TWO_STARTS, "passes": 1, "proposer": COARSE_PROPOSER, "proposer_passes": 1,
                      "proposer_checks": True},
    # the network asked less: two starts (zero motion and 0.7 m ahead) turned by the pair's best heading proposal,
    # 3 passes and 1 backward check each, no previous-step start (its rounds of re-searches cost more passes than
    # the rest): 8 passes a pair instead of ~40
    "keyframe-lean": {**_KEYFRAME_HYBRID, "passes": 3, "check_passes": 1, "starts": [(0.0, 0.0, 0.0), (0.7, 0.0, 0.0)],
                      "heading_proposals": 1},
    # the shipped coarse network's (``pretrained-coarse``): one pass from each of the four starts, then 1 more and a
    # backward check from the one the scans and covariance like best (6 passes a pair; chosen on intel, aces held
    # out: results/cost)
    "keyframe-coarse": {**_KEYFRAME_TWO_STARTS, "passes": 2, "screen_passes": 1},
}


def _lookup(kind: str, table: dict, name: str):
    try:
        return table[name]
    except KeyError:
        raise ConfigError(f"unknown {kind} preset {name!r}; one of {', '.join(table)}") from None


def matcher_preset(name: str) -> list[str]:
    """The overrides of matcher preset ``name`` (a copy)."""
    return list(_lookup("matcher", MATCHER_PRESETS, name))


def network_preset(name: str) -> dict:
    """The ``NetworkEstimator`` search keywords of network preset ``name`` (a copy; ``SearchOptions.from_dict``
    makes the record)."""
    return dict(_lookup("network", NETWORK_PRESETS, name))


def hybrid_preset(name: str) -> dict:
    """The ``hybrid_from_checkpoint`` keywords of hybrid preset ``name`` (a copy)."""
    return dict(_lookup("hybrid", HYBRID_PRESETS, name))
