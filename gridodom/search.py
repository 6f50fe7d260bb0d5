"""How a trained network is run on a pair: its search options as one typed record, ``SearchOptions``.

``gridodom.odometer.NetworkEstimator`` takes one; a checkpoint's
``inference`` record and the network presets (``gridodom.presets``) are its
``to_dict`` form. No torch here: the presets and the matcher-only commands
import this module.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from gridodom.errors import ConfigError, ValidationError

__all__ = ["SEARCH_AGREE_WEIGHT", "SEARCH_FIELDS", "SearchOptions"]

SEARCH_AGREE_WEIGHT = 50.0  # a search answer's score falls by this times the share of scan points that agree

Start = tuple[float, float, float]  # (dx m, dy m, dtheta rad)


@dataclass(frozen=True)
class SearchOptions:
    """How ``NetworkEstimator`` searches for a pair's relative pose; every value checked on construction.

    Each pass re-draws scan 1 through the estimate so far and adds the
    network's residual (``NetworkEstimator._refined``). With ``starts`` the
    passes run from each start, each answer checked backwards and by the
    scans' agreement (``_searched``), for steps beyond the training envelope
    (keyframe logs). With ``keyframe_m`` a chain of consecutive pairs is also
    matched against keyframes (``plan_keyframes``); the streaming ``Odometer``
    does the same. With a ``proposer`` a cheaper network makes the first
    passes of a pair, from zero motion or from each start, and of a keyframe
    match (``NetworkEstimator.proposer_network``).
    """

    passes: int = 1  # network passes per pair (>= 1)
    symmetric: bool = False  # also estimate the swapped pair and average the forward and inverted backward answers
    # (K, 3) starting estimates (dx m, dy m, dtheta rad) searched from; None: zero motion only, no search
    starts: tuple[Start, ...] | None = None
    check_passes: int = 2  # backward passes that check each start's answer (>= 1)
    agree_weight: float = SEARCH_AGREE_WEIGHT  # score per share of scan points that agree under an answer (>= 0)
    motion_start: bool = False  # (with starts) the previous step's answer is one more start: constant velocity
    motion_weight: float = 0.0  # (with motion_start) score per metre an answer lies from that guess (0: off)
    screen_keep: int = 0  # (with starts) answers that go on after screen_passes passes from every start (0: all)
    screen_passes: int = 2  # (with screen_keep, no proposer) passes before the screen, >= 1 and < passes
    # (with starts; 0: off) each start is searched turned by each of this many heading proposals of the pair, from
    # its scans' wall directions (gridodom.headings): the starts then span the step's translation, not its turn
    heading_proposals: int = 0
    keyframe_m: float = 0.0  # along a chain, match scans against a keyframe until this far from it, m (0: off)
    keyframe_deg: float = 30.0  # ... or this far in heading, deg (> 0)
    keyframe_passes: int = 2  # passes of a keyframe match, from the chained steps (>= 1)
    keyframe_fuse: float = 0.0  # fuse the direct steps into the keyframe matches, their covariances x this (0: off)
    keyframe_smooth: bool = False  # (with keyframe_fuse) smooth the fused matches offline (the Odometer filters)
    # (a warping model; 0: off) a pass draws scan 2 anew at the estimate snapped to a lattice of this many metres
    # and warp_anchor_deg degrees and warps its maps only by the rest (NetworkEstimator._pass)
    warp_anchor_m: float = 0.0
    warp_anchor_deg: float = 10.0
    # a cheaper network, a checkpoint (file, run folder or shipped name), runs the first passes (its passes find the
    # basin, this network's the centimetres): proposer_passes of them from zero motion before ``passes`` of this
    # one, and proposer_keyframe_passes of a keyframe match before ``keyframe_passes``; with starts, proposer_passes
    # from every start (and from the previous step's answer), the screen (screen_keep) scoring its answers
    proposer: str | None = None
    proposer_passes: int = 0
    proposer_keyframe_passes: int = 0
    proposer_checks: bool = False  # (with starts and proposer_passes) the backward check's passes are the proposer's

    def __post_init__(self):
        for name in ("passes", "check_passes", "screen_keep", "screen_passes", "heading_proposals", "keyframe_passes",
                     "proposer_passes", "proposer_keyframe_passes"):
            self._set(name, _whole(name, getattr(self, name)))
        for name in ("agree_weight", "motion_weight", "keyframe_m", "keyframe_deg", "keyframe_fuse", "warp_anchor_m",
                     "warp_anchor_deg"):
            self._set(name, _real(name, getattr(self, name)))
        for name in ("symmetric", "motion_start", "keyframe_smooth", "proposer_checks"):
            self._set(name, _flag(name, getattr(self, name)))
        if self.passes < 1:
            raise ValidationError(f"passes must be >= 1, got {self.passes}")
        if self.starts is not None:
            self._set("starts", _as_starts(self.starts))
        if self.check_passes < 1:
            raise ValidationError(f"check_passes must be >= 1, got {self.check_passes}")
        if not (math.isfinite(self.agree_weight) and self.agree_weight >= 0):
            raise ValidationError(f"agree_weight must be finite and >= 0, got {self.agree_weight}")
        if not (math.isfinite(self.motion_weight) and self.motion_weight >= 0):
            raise ValidationError(f"motion_weight must be finite and >= 0, got {self.motion_weight}")
        if self.motion_weight and not self.motion_start:
            raise ValidationError("motion_weight weighs answers by their distance from the previous step's: it needs "
                                  "motion_start")
        if self.screen_keep < 0:
            raise ValidationError(f"screen_keep must be >= 0 (0: off), got {self.screen_keep}")
        proposer_screens = self.starts is not None and self.proposer_passes > 0  # its passes are the screen's
        if self.screen_passes < 1 or (self.screen_keep and not proposer_screens
                                      and self.screen_passes >= self.passes):
            raise ValidationError(f"screen_passes must be >= 1 and < passes ({self.passes}), got {self.screen_passes}")
        if self.heading_proposals < 0:
            raise ValidationError(f"heading_proposals must be >= 0 (0: off), got {self.heading_proposals}")
        if self.heading_proposals and self.starts is None:
            raise ValidationError("heading_proposals turns the search's starts: it needs starts")
        if not (math.isfinite(self.keyframe_m) and self.keyframe_m >= 0 and math.isfinite(self.keyframe_deg)
                and self.keyframe_deg > 0):
            raise ValidationError(f"keyframe_m must be finite and >= 0 and keyframe_deg finite and > 0, "
                                  f"got {self.keyframe_m}, {self.keyframe_deg}")
        if self.keyframe_passes < 1:
            raise ValidationError(f"keyframe_passes must be >= 1, got {self.keyframe_passes}")
        if not (math.isfinite(self.keyframe_fuse) and self.keyframe_fuse >= 0):
            raise ValidationError(f"keyframe_fuse must be finite and >= 0, got {self.keyframe_fuse}")
        if not (math.isfinite(self.warp_anchor_m) and self.warp_anchor_m >= 0 and math.isfinite(self.warp_anchor_deg)
                and self.warp_anchor_deg > 0):
            raise ValidationError(f"warp_anchor_m must be finite and >= 0 and warp_anchor_deg finite and > 0, "
                                  f"got {self.warp_anchor_m}, {self.warp_anchor_deg}")
        if self.proposer is not None and not (isinstance(self.proposer, str) and self.proposer.strip()):
            raise ValidationError(f"proposer must be a checkpoint (a file, a run folder or a shipped network's "
                                  f"name), got {self.proposer!r}")
        if self.proposer_passes < 0 or self.proposer_keyframe_passes < 0:
            raise ValidationError(f"proposer_passes and proposer_keyframe_passes must be >= 0 (0: off), got "
                                  f"{self.proposer_passes}, {self.proposer_keyframe_passes}")
        if (self.proposer_passes or self.proposer_keyframe_passes) and self.proposer is None:
            raise ValidationError("proposer_passes / proposer_keyframe_passes run a proposer network's passes first: "
                                  "they need proposer (a checkpoint)")
        if self.proposer_checks and not (self.starts is not None and self.proposer_passes):
            raise ValidationError("proposer_checks runs a search's backward checks with the proposer network: it needs "
                                  "starts and proposer_passes")
        if self.keyframe_smooth and not self.keyframe_fuse:
            raise ValidationError("keyframe_smooth smooths the fused keyframe matches: it needs keyframe_fuse > 0")

    @property
    def proposes(self) -> bool:
        """Whether a proposer network runs any passes."""
        return bool(self.proposer_passes or self.proposer_keyframe_passes)

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)  # frozen: only __post_init__ normalises

    @classmethod
    def from_dict(cls, d) -> SearchOptions:
        """The options of a mapping (a checkpoint's ``inference`` record, a preset, a settings file); the fields
        it lacks keep their defaults. ConfigError naming an unknown key."""
        if d is None:
            d = {}
        if not isinstance(d, Mapping):
            raise ConfigError(f"search options: need a mapping of option names to values, got {type(d).__name__}")
        _check_keys(d)
        return cls(**d)

    def to_dict(self) -> dict:
        """Every field, plain types only (``starts`` as lists): for checkpoints, JSON and YAML."""
        d = dataclasses.asdict(self)
        d["starts"] = None if self.starts is None else [list(s) for s in self.starts]
        return d

    def replace(self, **fields) -> SearchOptions:
        """A copy with ``fields`` changed, checked again; ConfigError naming a keyword that is not a field."""
        _check_keys(fields)
        return dataclasses.replace(self, **fields)


SEARCH_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SearchOptions))


def _check_keys(d: dict) -> None:
    unknown = [k for k in d if k not in SEARCH_FIELDS]
    if unknown:
        raise ConfigError(f"unknown search option{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
                          f"known: {', '.join(SEARCH_FIELDS)}")


def _whole(name: str, value) -> int:
    """A count: an integer, or a float without a fraction (a YAML ``4.0``)."""
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer():
        return int(value)
    raise ValidationError(f"{name} must be a whole number, got {value!r}")


def _real(name: str, value) -> float:
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value)
    raise ValidationError(f"{name} must be a number, got {value!r}")


def _flag(name: str, value) -> bool:
    """True / False (or 1 / 0): a string such as ``"false"`` is refused, not taken as true."""
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, numbers.Integral) and value in (0, 1)):
        return bool(value)
    raise ValidationError(f"{name} must be true or false, got {value!r}")


def _as_starts(starts) -> tuple[Start, ...]:
    """(K, 3) starting estimates (dx m, dy m, dtheta rad) from a sequence of triples; ValidationError otherwise."""
    try:
        out = np.asarray(starts, np.float64).reshape(-1, 3)
    except (TypeError, ValueError) as e:
        raise ValidationError(f"starts: need (dx, dy, dtheta) triples, got {starts!r}") from e
    if not len(out) or not np.all(np.isfinite(out)):
        raise ValidationError(f"starts: need at least one finite (dx, dy, dtheta) triple, got {starts!r}")
    return tuple((float(x), float(y), float(t)) for x, y, t in out)
