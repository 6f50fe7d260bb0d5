"""Running any pair estimator over sequences: the one evaluation loop every method uses.

A method is a ``PairEstimator``: given a sequence and index arrays of scan
pairs (previous, current) it returns the relative poses ``T^ = inv(P_prev) *
P_cur`` with covariances and a per-pair ok flag. ``run_sequence`` walks a
sequence (every ``skip``-th scan, at most ``max_steps`` steps), times the
method, substitutes zero motion for a failed step (and counts it) instead of
crashing, and returns a ``metrics.StepResult``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from gridodom.errors import ValidationError
from gridodom.metrics import StepResult, sequence_row, summary_row
from gridodom.scan import Sequence

__all__ = ["Estimates", "PairEstimator", "select_indices", "run_sequence", "evaluate", "Evaluation"]


@dataclass
class Estimates:
    """Output of a pair estimator for M pairs."""

    poses: np.ndarray  # (M, 3) relative poses of cur in the frame of prev
    cov: np.ndarray | None = None  # (M, 3, 3) or None
    ok: np.ndarray | None = None  # (M,) bool; None means all ok

    def __post_init__(self):
        self.poses = np.asarray(self.poses, np.float64).reshape(-1, 3)
        m = len(self.poses)
        if self.cov is not None:
            self.cov = np.asarray(self.cov, np.float64).reshape(m, 3, 3)
        ok = np.ones(m, bool) if self.ok is None else np.asarray(self.ok, bool).reshape(m)
        # a non-finite pose is a failure, whatever the method said
        self.ok = ok & np.all(np.isfinite(self.poses), axis=1)


@runtime_checkable
class PairEstimator(Protocol):
    """Anything that estimates relative poses of scan pairs of a sequence."""

    name: str

    def estimate(self, seq: Sequence, prev: np.ndarray, cur: np.ndarray) -> Estimates: ...


def select_indices(n: int, skip: int = 1, max_steps: int | None = None) -> np.ndarray:
    """Scan indices used: every ``skip``-th, at most ``max_steps + 1`` of them."""
    if skip < 1:
        raise ValidationError(f"skip must be >= 1, got {skip}")
    if max_steps is not None and max_steps < 1:
        raise ValidationError(f"max_steps must be >= 1, got {max_steps}")
    idx = np.arange(0, n, skip)
    if max_steps is not None:
        idx = idx[: max_steps + 1]
    return idx


def _estimate_safely(est: PairEstimator, seq: Sequence, prev, cur, log) -> Estimates:
    """Call the estimator; if a batch raises, retry pair by pair and flag the ones that fail."""
    try:
        return est.estimate(seq, prev, cur)
    except Exception as e:  # noqa: BLE001 - an evaluation counts failures, it does not crash
        if len(prev) == 1:
            log(f"{est.name}: {seq.name} pair ({prev[0]}, {cur[0]}) failed: {type(e).__name__}: {e}")
            return Estimates(np.full((1, 3), np.nan), None, np.zeros(1, bool))
    parts = [_estimate_safely(est, seq, prev[k : k + 1], cur[k : k + 1], log) for k in range(len(prev))]
    covs = [p.cov for p in parts]
    cov = None
    if any(c is not None for c in covs):
        cov = np.concatenate([c if c is not None else np.full((1, 3, 3), np.nan) for c in covs])
    return Estimates(np.concatenate([p.poses for p in parts]), cov, np.concatenate([p.ok for p in parts]))


def run_sequence(est: PairEstimator, seq: Sequence, skip: int = 1, max_steps: int | None = None,
                 batch_size: int = 256, progress: bool = True, log=print) -> StepResult:
    """Run ``est`` over consecutive (every ``skip``-th) scan pairs of ``seq``."""
    idx = select_indices(len(seq), skip, max_steps)
    if len(idx) < 2:
        raise ValidationError(f"{seq.name}: fewer than two scans to pair (len {len(seq)}, skip {skip})")
    prev, cur = idx[:-1], idx[1:]
    poses, covs, oks = [], [], []
    seconds = cpu = 0.0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(prev), desc=f"{est.name} {seq.name}", unit="pair", leave=False)
    for s in range(0, len(prev), batch_size):
        p, c = prev[s : s + batch_size], cur[s : s + batch_size]
        t0, c0 = time.perf_counter(), time.process_time()
        out = _estimate_safely(est, seq, p, c, log)
        seconds += time.perf_counter() - t0
        cpu += time.process_time() - c0  # of every thread of the process
        poses.append(out.poses)
        covs.append(out.cov)
        oks.append(out.ok)
        if bar is not None:
            bar.update(len(p))
    if bar is not None:
        bar.close()
    pose = np.concatenate(poses)
    ok = np.concatenate(oks)
    pose[~ok] = 0.0  # zero motion for failed steps, counted in fail_rate
    cov = None
    if all(c is not None for c in covs):
        cov = np.concatenate(covs)
    return StepResult(
        name=seq.name,
        est_rel=pose,
        timestamps=seq.timestamps[idx],
        ref_poses=None if seq.poses is None else seq.poses[idx],
        cov=cov,
        flagged=~ok,
        seconds=seconds,
        cpu_seconds=cpu,
    )


@dataclass
class Evaluation:
    """A method's results over a set of sequences."""

    method: str
    results: list[StepResult]
    rows: list[dict]
    summary: dict


def evaluate(est: PairEstimator, sequences: list[Sequence], skip: int = 1,
             max_steps: int | None = None, batch_size: int = 256, progress: bool = True,
             log=print) -> Evaluation:
    """Run ``est`` on every sequence and compute the metric rows and the pooled summary."""
    results = [run_sequence(est, s, skip, max_steps, batch_size, progress, log) for s in sequences]
    rows = [sequence_row(r) for r in results]
    return Evaluation(est.name, results, rows, summary_row(results, rows))
