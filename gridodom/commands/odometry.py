"""Odometry on your own data: ``python -m gridodom.odometry INPUT --out DIR [--method auto|...]``.

INPUT is a CARMEN log (plain or gzip), a ROS 1 / ROS 2 bag (``--scan-topic``,
optional ``--odom-topic`` for wheel odometry and ``--pose-topic`` for a
reference), a data set folder (``manifest.json``) or a sequence ``.npz``. No
reference is needed; where the data carry one, the usual metrics are written
and printed too.

``--method network`` and ``--method hybrid`` use the shipped weights unless
``--checkpoint`` names others; on a keyframe log the hybrid sends the pairs it
escalates to the wide coarse-to-fine matcher (and asks it too where the network
is unsure, keeping the answer the scans agree with more). There the network
alone searches from the starts of the ``keyframe-search`` preset (gridodom.presets)
and from the previous step's answer, the shipped coarse network walking every
start and the network finishing the best three, each answer checked backwards
and by how many scan points agree under it; the hybrid's network searches as the
``keyframe-wide`` preset says: the coarse network makes one pass from two starts,
each turned by the pair's two best heading proposals, and the network one pass from
the answer the scans like best (``--checkpoint pretrained-coarse``: the coarse
network alone, as ``keyframe-coarse``).

Steps: check ``--out`` and the checkpoint before any work; read the input into sequences; choose the method (``auto``: the hybrid
with ``--checkpoint``; else the matcher with the wheel odometry as its window centre and a prior in its score
where every sequence has odometry and a sample of pairs matched from the scans alone agrees with it
(``baselines.odometry_check``; odometry that lies is named and not used); else the keyframe hybrid (the shipped
networks, the wide-window matcher where they are unsure) for sparse logs, scans matched (every ``--skip``-th)
more than ``SPARSE_INTERVAL_S`` apart, and the 10 Hz hybrid otherwise (one pass of the network centring a window of
every heading: the 10 Hz matcher's answers, in a fraction of its time); what it chose and why is printed); write
the resolved settings (``settings.json``); run the method
through the evaluation pipeline (``report.evaluate_and_write``: TUM trajectories, PNGs, ``estimates/``,
``metrics.json``), timing each sequence's first step apart (it includes numba's compiling on a fresh install);
write the per-step estimates with their covariances as CSV; draw each sequence's occupancy map from the scans
at the estimated poses (``maps/<seq>.pgm`` + ``.yaml`` for ROS map_server, ``<seq>.png``,
``<seq>-trajectory.png``); print time per scan and the real-time factor at the log's own rate. A run stopped
by Ctrl-C or SIGTERM keeps what it did and says what; run again into the same ``--out`` to go on from there.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import logging
import math
import os
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from baselines.fusion import FusedOdometry
from baselines.methods import csm, csm_coarse_to_fine
from baselines.odometry_check import OdometryVerdict, check_odometry
from baselines.odometry_guard import OdometryGuard
from data_tools.readers import read_input
from gridodom import __version__
from gridodom.cli import run_main
from gridodom.errors import ConfigError, GridodomError, ValidationError
from gridodom.evaluation import Estimates, select_indices
from gridodom.interrupt import graceful_stop
from gridodom.io import atomic_write_json, atomic_write_text
from gridodom.map_files import write_map_png, write_ros_map
from gridodom.maps import occupancy_map
from gridodom.presets import (
    CSM_CONFIG,
    SPARSE_INTERVAL_S,
    hybrid_preset,
    matcher_preset,
    network_preset,
)
from gridodom.report import evaluate_and_write, format_value
from gridodom.scan import Sequence

__all__ = ["METHODS", "MethodChoice", "read_input", "median_interval_s", "is_sparse", "method_choice",
           "choose_method", "method_presets", "build_method", "estimates_csv", "run_settings", "write_maps",
           "OdometryRun", "odometry", "main"]

logger = logging.getLogger(__name__)

CSM_METHODS = ("csm", "csm-odom", "csm-odom-prior")  # the matcher presets of the same names
NETWORK_METHODS = ("network", "hybrid")  # the methods that load a checkpoint (and torch)
ODOMETRY_METHODS = ("csm-odom", "csm-odom-prior", "fused")  # the methods that take the wheel odometry
METHODS = ("auto", *CSM_METHODS, "csm-wide", "fused", *NETWORK_METHODS)
MAP_RESOLUTION_M = 0.05  # default cell of the maps drawn from the estimate
SETTINGS = "settings.json"


def median_interval_s(sequences: list[Sequence], skip: int = 1) -> float:
    """The median time (s) between the scans matched (every ``skip``-th) over all sequences; 0 without any."""
    if skip < 1:
        raise ValidationError(f"skip must be >= 1, got {skip}")
    dts = np.concatenate([np.diff(s.timestamps[::skip]) for s in sequences]) if sequences else np.zeros(0)
    return float(np.median(dts)) if len(dts) else 0.0


def is_sparse(sequences: list[Sequence], skip: int = 1) -> bool:
    """A keyframe log: the median interval between the scans matched (every ``skip``-th) is above
    ``SPARSE_INTERVAL_S`` (or the stamps say nothing)."""
    interval = median_interval_s(sequences, skip)
    return interval > SPARSE_INTERVAL_S or interval <= 0


class MethodChoice(NamedTuple):
    """What ``--method auto`` runs and why, in words a user reads (``auto: hybrid (10 Hz stream: ...)``)."""

    name: str
    reason: str


def method_choice(sequences: list[Sequence], checkpoint: str | None, skip: int = 1,
                  odometry: list[OdometryVerdict] | None = None, learned: bool = True) -> MethodChoice:
    """What ``--method auto`` runs on these sequences, and why (see the module docstring). ``odometry``: the
    verdicts of ``check_odometry`` on the sequences' wheel odometry (None: not checked, trusted as it is).
    ``learned=False``: a matcher only (``gridodom label``: labels come from the scans and the matcher alone)."""
    interval = median_interval_s(sequences, skip)  # checks skip, whatever is chosen
    between = "the scans matched" if skip > 1 else "scans"
    if checkpoint:
        return MethodChoice("hybrid", "--checkpoint given")
    untrusted = [v for v in odometry or () if not v.trusted]
    if sequences and all(s.odometry is not None for s in sequences):
        if not untrusted:
            return MethodChoice("csm-odom-prior", "every sequence has wheel odometry"
                                + (" and it agrees with the scans" if odometry else ""))
        why = f"wheel odometry not used: {untrusted[0].reason}; "
    else:
        why = ""
    # on keyframe logs the hybrid (the shipped networks centring the matcher, the wide matcher where they are
    # unsure) failed as few steps as the wide matcher or fewer on every log measured (results/cost)
    keyframe, because = ("hybrid", "; the hybrid fails as few steps or fewer there") if learned else ("csm-wide", "")
    if interval <= 0:
        return MethodChoice(keyframe, why + "the time stamps give no interval between scans: taken for a "
                                            "keyframe log" + because)
    if interval > SPARSE_INTERVAL_S:
        return MethodChoice(keyframe, why + f"keyframe log: median {interval:.2g} s between {between}" + because)
    # on a stream the hybrid's window of every heading gives the matcher's answer wherever it lies inside the window,
    # and where it does not, it kept the network's basin against the matcher's alias (results/cost)
    stream, because = ("hybrid", "; the hybrid answers as the matcher does or better, in a fraction of its "
                                 "time") if learned else ("csm", "")
    return MethodChoice(stream, why + f"{1 / interval:.3g} Hz stream: median {interval:.2f} s between {between}"
                        + because)


def check_wheel_odometry(sequences: list[Sequence], skip: int = 1, csm_config: str = CSM_CONFIG,
                         overrides=()) -> list[OdometryVerdict]:
    """``check_odometry`` on every sequence, with the matcher auto would run without odometry (the wide one on a
    keyframe log, the 10 Hz window otherwise); [] where a sequence has no odometry (nothing to check)."""
    if not sequences or any(s.odometry is None for s in sequences):
        return []
    matcher = build_method("csm-wide" if is_sparse(sequences, skip) else "csm", None, csm_config, overrides)
    return [check_odometry(s, matcher, skip=skip) for s in sequences]


def choose_method(sequences: list[Sequence], checkpoint: str | None, skip: int = 1) -> str:
    """The name of ``method_choice``."""
    return method_choice(sequences, checkpoint, skip).name


def method_presets(name: str, sparse: bool = False, checkpoint: str | None = None) -> dict[str, dict]:
    """The presets (``gridodom.presets``) that method ``name`` runs with: ``{kind: {preset name: values}}``.

    The keyframe hybrid (``sparse``) runs ``keyframe-wide`` (the coarse network's screen, then one pass of the
    network), and the coarse network's own preset where ``checkpoint`` is that network.
    """
    if name in CSM_METHODS or name == "fused":
        return {"matcher": {name: matcher_preset(name)}}
    if name == "csm-wide":
        return {"matcher": {k: matcher_preset(k) for k in ("wide-coarse", "wide-fine")}}
    if name == "network":
        preset = "keyframe-search" if sparse else "stream"
        return {"network": {preset: network_preset(preset)}}
    if name == "hybrid":
        preset = ("keyframe-coarse" if _network_checkpoint(checkpoint) == _coarse() else "keyframe-wide") \
            if sparse else "stream"
        return {"hybrid": {preset: hybrid_preset(preset)}}
    raise ConfigError(f"unknown method {name!r}; one of {', '.join(METHODS)}")


def _network_checkpoint(checkpoint: str | None) -> str:
    """``checkpoint``, or the name of the shipped weights, the universal network (gridodom.checkpoint imports torch:
    imported here)."""
    from gridodom.checkpoint import PRETRAINED

    return str(checkpoint) if checkpoint else PRETRAINED


def _coarse() -> str:
    from gridodom.checkpoint import PRETRAINED_COARSE

    return PRETRAINED_COARSE


def build_method(name: str, checkpoint: str | None = None, csm_config: str = CSM_CONFIG, overrides=(),
                 sparse: bool = False):
    """The ``PairEstimator`` of ``name`` (one of ``METHODS`` but auto).

    ``network`` and ``hybrid`` take ``checkpoint`` (default: the shipped weights, ``"pretrained"``); on a ``sparse``
    (keyframe) log the hybrid's escalations go to the wide coarse-to-fine matcher.
    """
    presets = method_presets(name, sparse, checkpoint)
    if name in CSM_METHODS:
        return csm(csm_config, [*presets["matcher"][name], *overrides], name=name)
    if name == "csm-wide":
        return csm_coarse_to_fine(csm_config, [*presets["matcher"]["wide-coarse"], *overrides],
                                  [*presets["matcher"]["wide-fine"], *overrides], name=name)
    if name == "fused":
        inner = csm(csm_config, [*presets["matcher"]["fused"], *overrides], name="csm-odom")
        return FusedOdometry(inner, inner.config.odometry_noise, name="fused")  # the config's robot noise
    # The networks import torch (and torchvision): imported here, where one is built, so that a matcher run and
    # ``--help`` load neither.
    checkpoint = _network_checkpoint(checkpoint)
    (kw,) = next(iter(presets.values())).values()
    if name == "network":
        from gridodom.odometer import estimator_from_checkpoint

        return estimator_from_checkpoint(checkpoint, precision="auto", **kw)
    import baselines.scan1d  # noqa: F401  (registers the scan1d models and the bins1d encoder)
    from baselines.hybrid import hybrid_from_checkpoint

    for key in ("fallback_coarse", "fallback_fine"):  # the user's overrides reach the fallback too
        if key in kw:
            kw[key] = [*kw[key], *overrides]
    return hybrid_from_checkpoint(checkpoint, csm_config, list(overrides), **kw)


class _FirstStepTimed:
    """A ``PairEstimator`` that runs ``inner`` with each sequence's first pair on its own and times it apart:
    it includes what a first call costs (numba compiling on a fresh install, loading cached kernels, warming a
    network), which is not the time per scan. ``first_s`` / ``rest_s`` / ``rest_steps``: per sequence name.

    The estimators keep their state across calls (the evaluation batches pairs), so splitting a batch changes
    no estimate.
    """

    def __init__(self, inner):
        self.inner = inner
        self.name = inner.name
        self.first_s: dict[str, float] = {}
        self.rest_s: dict[str, float] = {}
        self.rest_steps: dict[str, int] = {}

    def __getattr__(self, key):  # anything else a caller asks of the method (only for names not set above)
        return getattr(self.inner, key)

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev, cur = np.asarray(prev).reshape(-1), np.asarray(cur).reshape(-1)
        parts = []
        if seq.name not in self.first_s and len(prev):
            self.first_s[seq.name] = math.nan  # a first call that raises is not tried as first again
            t0 = time.perf_counter()
            parts.append(self.inner.estimate(seq, prev[:1], cur[:1]))
            self.first_s[seq.name] = time.perf_counter() - t0
            prev, cur = prev[1:], cur[1:]
        if len(prev):
            t0 = time.perf_counter()
            parts.append(self.inner.estimate(seq, prev, cur))
            self.rest_s[seq.name] = self.rest_s.get(seq.name, 0.0) + time.perf_counter() - t0
            self.rest_steps[seq.name] = self.rest_steps.get(seq.name, 0) + len(prev)
        if len(parts) == 1:
            return parts[0]
        covs = [p.cov for p in parts]
        cov = None if any(c is None for c in covs) else np.concatenate(covs)
        return Estimates(np.concatenate([p.poses for p in parts]), cov, np.concatenate([p.ok for p in parts]))

    def timing(self, name: str) -> dict:
        """``first_step_s`` (includes compiling) and ``ms_per_scan`` over the steps after it, of sequence ``name``."""
        steps = self.rest_steps.get(name, 0)
        return {"first_step_s": self.first_s.get(name, math.nan), "steps_after_first": steps,
                "ms_per_scan": 1000 * self.rest_s[name] / steps if steps else math.nan}


def estimates_csv(res) -> str:
    """Per step: the two scans' stamps, the relative pose, its covariance (upper triangle) and ok."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["t_prev", "t_cur", "dx_m", "dy_m", "dtheta_rad", "cov_xx", "cov_xy", "cov_xt", "cov_yy", "cov_yt",
                "cov_tt", "ok"])
    cov = res.cov if res.cov is not None else np.full((res.steps, 3, 3), np.nan)
    iu = np.triu_indices(3)
    for k in range(res.steps):
        w.writerow([f"{res.timestamps[k]:.6f}", f"{res.timestamps[k + 1]:.6f}",
                    *(f"{v:.6g}" for v in res.est_rel[k]), *(f"{v:.6g}" for v in cov[k][iu]),
                    int(not res.flagged[k])])
    return buf.getvalue()


def _sensor_record(seq: Sequence, skip: int) -> dict:
    """What the input says about its sensor and its scans (for settings.json)."""
    beams = np.isfinite(seq.angles).sum(axis=1)
    dts = np.diff(seq.timestamps[::skip])
    return {"name": seq.name, "scans": len(seq), "sensor": seq.sensor.name,
            "beams": int(beams.max()) if len(beams) else 0, "fov_deg": math.degrees(seq.sensor.fov_rad),
            "min_range_m": seq.sensor.min_range_m, "max_range_m": seq.sensor.max_range_m,
            "rate_hz": seq.sensor.rate_hz, "median_interval_s": float(np.median(dts)) if len(dts) else None,
            "wheel_odometry": seq.odometry is not None, "reference": seq.poses is not None,
            "source": seq.sensor.source}


def _matcher_configs(est) -> dict:
    """The resolved matcher configs (``MatcherConfig`` dataclasses) of a built method, where it has them: its own,
    its coarse / fine / inner matchers', the hybrid's small window and its fallback's."""
    out = {}

    def add(key, cfg):
        if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
            out[key] = dataclasses.asdict(cfg)

    add("matcher", getattr(est, "config", None))
    add("matcher", getattr(est, "matcher", None))  # the hybrid's window around the network's answer
    for part in ("coarse", "fine", "inner"):
        add(part, getattr(getattr(est, part, None), "config", None))
    fallback = getattr(est, "fallback", None)
    add("fallback", getattr(fallback, "config", None))
    for part in ("coarse", "fine"):
        add(f"fallback_{part}", getattr(getattr(fallback, part, None), "config", None))
    return out


def run_settings(sequences: list[Sequence], method: str, choice: MethodChoice, checkpoint: str | None,
                 csm_config: str, overrides, skip: int, max_steps: int | None, map_resolution_m: float | None,
                 sparse: bool, source: dict | None = None, est=None) -> dict:
    """The resolved settings of a run: everything needed to run it again (``settings.json``)."""
    doc = {
        "gridodom_version": __version__,
        **(source or {}),  # the input and how it was read, and the command line
        "method": {"requested": method, "run": choice.name, "reason": choice.reason},
        "checkpoint": _network_checkpoint(checkpoint) if choice.name in NETWORK_METHODS
        else checkpoint,
        "csm_config": str(csm_config),
        "overrides": list(overrides),
        "keyframe_log": bool(sparse),
        "presets": method_presets(choice.name, sparse, checkpoint),
        "skip": skip,
        "max_steps": max_steps,
        "map_resolution_m": map_resolution_m,  # None: no map
        "sequences": [_sensor_record(s, skip) for s in sequences],
    }
    if est is not None:
        doc["matcher_config"] = _matcher_configs(est)
        network = getattr(est, "network", est)  # the hybrid's network, or the network itself
        search = getattr(network, "search", None)
        if hasattr(search, "to_dict"):
            doc["network_search"] = search.to_dict()  # the checkpoint's record with the preset over it, resolved
    return doc


def write_maps(out, ev, sequences: list[Sequence], skip: int = 1, max_steps: int | None = None,
               resolution_m: float = MAP_RESOLUTION_M) -> dict[str, dict]:
    """Per sequence, the occupancy map of its scans at the estimated poses, as ``maps/<seq>.pgm`` + ``.yaml``
    (ROS map_server), ``.png`` and ``-trajectory.png``; ``{sequence: {"seconds", "cells", ...}}``. A map that
    cannot be drawn (e.g. a diverged estimate spanning kilometres) is skipped with a warning."""
    maps = Path(out) / "maps"
    by_name = {s.name: s for s in sequences}
    done = {}
    for res in ev.results:
        seq = by_name[res.name]
        idx = select_indices(len(seq), skip, max_steps)
        poses = res.est_poses()  # failed steps chain as zero motion: they are in the trajectory too
        t0 = time.perf_counter()
        try:
            m = occupancy_map(seq.ranges[idx], seq.angles[idx], poses, seq.sensor.max_range_m, resolution_m)
        except GridodomError as e:
            logger.warning(f"{res.name}: no map: {e}")
            continue
        seconds = time.perf_counter() - t0
        write_ros_map(maps / f"{res.name}.pgm", m)
        title = f"{ev.method} on {res.name}: map at {resolution_m:g} m drawn from the estimate"
        write_map_png(maps / f"{res.name}.png", m, title=title)
        write_map_png(maps / f"{res.name}-trajectory.png", m, poses, title=title)
        done[res.name] = {"seconds": seconds, "width_cells": m.shape[1], "height_cells": m.shape[0],
                          "scans": len(idx)}
        logger.info(f"{res.name}: map of {len(idx)} scans, {m.shape[1]} x {m.shape[0]} cells, "
                    f"{1000 * seconds:.0f} ms: {maps / (res.name + '.pgm')}")
    return done


@dataclasses.dataclass
class OdometryRun:
    """What ``odometry`` did: the evaluation, the method's choice, the settings written, first-step timings
    and the maps (sequence -> what ``write_maps`` says)."""

    evaluation: object  # gridodom.evaluation.Evaluation
    choice: MethodChoice
    settings: dict
    timing: dict[str, dict]
    maps: dict[str, dict]


def odometry(sequences: list[Sequence], method: str, out, checkpoint: str | None = None,
             csm_config: str = CSM_CONFIG, overrides=(), skip: int = 1, max_steps: int | None = None,
             plots: bool = True, progress: bool = True, map_resolution_m: float | None = MAP_RESOLUTION_M,
             source: dict | None = None, resume: bool = True, threads: int | None = 0,
             check_odometry: bool = True) -> OdometryRun:
    """Run ``method`` over ``sequences`` and write the trajectory files, ``settings.json`` and (with a
    ``map_resolution_m``; None: none) the maps into ``out``. ``source``: how the input was read, for the
    settings. ``resume``: a rerun with the same settings into the same ``out`` goes on where a stopped one
    stopped. ``threads``: CPU threads (0: follow the machine's load; None: leave them). ``check_odometry``:
    before the wheel odometry is used (by auto, by a method that takes it, to fill failed steps), a sample of
    pairs matched from the scans alone says whether it agrees with them (``baselines.odometry_check``)."""
    out = Path(out)
    uses_odometry = method == "auto" or method in ODOMETRY_METHODS
    t0 = time.perf_counter()
    verdicts = check_wheel_odometry(sequences, skip, csm_config, overrides) if check_odometry and uses_odometry \
        else []
    if verdicts:
        logger.info(f"odometry checked against the scans of {sum(v.pairs for v in verdicts)} sampled pairs in "
                    f"{time.perf_counter() - t0:.1f} s (includes compiling the matcher on a fresh install)")
    for s, v in zip(sequences, verdicts):
        if not v.trusted:
            logger.warning(f"{s.name}: {v.reason}" + ("" if method == "auto" else f"; --method {method} uses it"))
        elif v.warning:
            logger.warning(f"{s.name}: {v.warning}")
    choice = (method_choice(sequences, checkpoint, skip, verdicts) if method == "auto"
              else MethodChoice(method, f"--method {method}"))
    if method == "auto":
        logger.info(f"auto: {choice.name} ({choice.reason})")
    sparse = is_sparse(sequences, skip)
    est = build_method(choice.name, checkpoint, csm_config, overrides, sparse=sparse)
    if choice.name in ODOMETRY_METHODS and any(not v.trusted for v in verdicts):
        # the user asked for odometry the scans contradict: every pair is matched without it too, and the
        # answer the scans agree with more stays
        scans_only = "csm-wide" if sparse else "csm"
        est = OdometryGuard(est, build_method(scans_only, None, csm_config, overrides), name=choice.name,
                            every_pair=True)
        logger.warning(f"--method {choice.name}: every pair is matched again by {scans_only}, and the answer the "
                       f"scans agree with more stays")
    settings = run_settings(sequences, method, choice, checkpoint, csm_config, overrides, skip, max_steps,
                            map_resolution_m, sparse, source, est)
    settings["odometry_check"] = {s.name: v.to_dict() for s, v in zip(sequences, verdicts)}
    atomic_write_json(out / SETTINGS, settings)  # before the run: an interrupted run still says what it was
    timed = _FirstStepTimed(est)
    config = {"method": choice.name, "requested": method, "reason": choice.reason, "checkpoint": checkpoint,
              "csm_config": csm_config, "overrides": list(overrides), "settings": SETTINGS}
    fill_odometry = all(v.trusted for v in verdicts)  # a failed step takes the odometry only where it is right
    ev = evaluate_and_write(timed, sequences, out, config, skip, max_steps, plots=plots, progress=progress,
                            resume=resume, fill_odometry=fill_odometry, threads=threads)
    for res in ev.results:
        atomic_write_text(out / "estimates" / f"{res.name}.csv", estimates_csv(res))
    timing = {res.name: timed.timing(res.name) for res in ev.results}
    maps = {} if map_resolution_m is None else write_maps(out, ev, sequences, skip, max_steps, map_resolution_m)
    return OdometryRun(ev, choice, settings, timing, maps)


def _report(run: OdometryRun, out: Path) -> str:
    ev = run.evaluation
    lines = [f"method {ev.method}: {out}"]  # auto's choice and reason: logged before the run
    for res, row in zip(ev.results, ev.rows):
        t = run.timing[res.name]
        duration = float(res.timestamps[-1] - res.timestamps[0])
        ms = t["ms_per_scan"]
        speed = (f"{ms:.2f} ms per scan after the first step (first step {t['first_step_s']:.2f} s, includes "
                 f"compiling)" if math.isfinite(ms) else f"one step, {t['first_step_s']:.2f} s (includes compiling)")
        rate = (f", real-time factor {1000 * duration / res.steps / ms:.1f}x the log's rate"
                if duration > 0 and math.isfinite(ms) and ms > 0 else "")
        lines.append(f"  {res.name}: {res.steps} steps, {speed}{rate}, {int(res.flagged.sum())} flagged as failed by "
                     f"the method; trajectory {out / 'trajectories' / (res.name + '.tum')}")
        if res.name in run.maps:
            lines.append(f"    map: {out / 'maps' / (res.name + '.pgm')} (+ .yaml, .png, -trajectory.png)")
        if res.ref_poses is not None:
            lines.append(f"    against the reference: {format_value(row['fail_rate'], 'fail_rate')} of the steps "
                         f"off by > 0.2 m or 5 deg, RMS {format_value(row['rms_trans_m'], 'rms_trans_m')} m / "
                         f"{format_value(row['rms_rot_deg'])} deg per step, 10 m segments "
                         f"{format_value(row['seg10_trans_pct'])} % / {format_value(row['seg10_rot_deg_per_m'])} deg/m, "
                         f"end {format_value(row['end_trans_m'], 'end_trans_m')} m")
    lines.append(f"  settings: {out / SETTINGS}")
    return "\n".join(lines)


def check_paths(out: Path, method: str, checkpoint: str | None) -> None:
    """Before any work, one line each: ``--out`` must be a folder that can be written (it need not exist yet),
    the checkpoint of a network method must load. Nothing is created."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: is a file, not a folder")
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(f"--out {out}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {out}: {parent} is not writable")
    if method in NETWORK_METHODS or checkpoint:
        # torch: only where a network runs; the defaults are both shipped networks (the coarse one screens)
        from gridodom.checkpoint import PRETRAINED, PRETRAINED_COARSE, load_checkpoint

        for name in [checkpoint] if checkpoint else [PRETRAINED, PRETRAINED_COARSE]:
            load_checkpoint(name)  # CheckpointError naming the file and what is wrong


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="gridodom odometry", description=__doc__.split("\n")[0])
    p.add_argument("input", help="CARMEN log, ROS bag, data set folder or sequence .npz")
    p.add_argument("--out", type=Path, required=True, help="output folder (a rerun into it goes on where a "
                                                           "stopped run stopped)")
    p.add_argument("--method", default="auto", choices=METHODS)
    p.add_argument("--checkpoint", default=None,
                   help="network checkpoint or run folder for the methods network and hybrid (default: "
                        "'pretrained', the shipped weights; 'pretrained-coarse' is the shipped coarse "
                        "network, which screens the keyframe searches)")
    p.add_argument("--csm-config", default=CSM_CONFIG, help="the matcher's config")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a matcher config key")
    p.add_argument("--scan-topic", default=None, help="ROS bags: the LaserScan topic (default: the only one)")
    p.add_argument("--odom-topic", default=None, help="ROS bags: wheel odometry (Odometry / PoseStamped / tf)")
    p.add_argument("--pose-topic", default=None, help="ROS bags: reference poses, if any")
    p.add_argument("--split", default="all", help="data set folders: which split")
    p.add_argument("--lenient", action="store_true", help="CARMEN logs: read the intact part of a damaged log")
    p.add_argument("--max-range", type=float, default=None, metavar="M",
                   help="CARMEN logs: the scanner's maximum range in metres (default: from the log and its scans)")
    p.add_argument("--max-steps", type=int, default=None)
    p.add_argument("--skip", type=int, default=1)
    p.add_argument("--threads", type=int, default=0,
                   help="CPU threads (default 0: follow the machine's load, as training does)")
    p.add_argument("--fresh", action="store_true", help="start over instead of going on from a stopped run in --out")
    p.add_argument("--no-odometry-check", action="store_true",
                   help="trust the wheel odometry without matching a sample of pairs from the scans first")
    p.add_argument("--map-resolution", type=float, default=MAP_RESOLUTION_M, metavar="M",
                   help=f"cell of the maps drawn from the estimate, in metres (default {MAP_RESOLUTION_M})")
    p.add_argument("--no-map", action="store_true", help="draw no map")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    if not (a.map_resolution > 0 and math.isfinite(a.map_resolution)):
        raise ConfigError(f"--map-resolution must be > 0 m, got {a.map_resolution}")
    if a.threads < 0:
        raise ConfigError(f"--threads must be >= 0, got {a.threads}")
    check_paths(a.out, a.method, a.checkpoint)
    seqs = read_input(a.input, a.scan_topic, a.odom_topic, a.pose_topic, a.split, lenient=a.lenient,
                      max_range_m=a.max_range)
    source = {"input": str(Path(a.input).resolve()), "scan_topic": a.scan_topic, "odom_topic": a.odom_topic,
              "pose_topic": a.pose_topic, "split": a.split, "lenient": a.lenient, "max_range_m": a.max_range,
              "command": ["gridodom", "odometry", *(sys.argv[1:] if argv is None else argv)]}
    topics = {s.extra.get("scan_topic") for s in seqs} - {None, a.scan_topic}
    if topics:
        logger.info(f"scans from {', '.join(sorted(topics))} (the bag's only LaserScan topic)")
    with graceful_stop("raise"):
        run = odometry(seqs, a.method, a.out, a.checkpoint, a.csm_config, a.set, a.skip, a.max_steps,
                       plots=not a.no_plots, progress=not a.no_progress,
                       map_resolution_m=None if a.no_map else a.map_resolution, source=source,
                       resume=not a.fresh, threads=a.threads, check_odometry=not a.no_odometry_check)
    print(_report(run, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
