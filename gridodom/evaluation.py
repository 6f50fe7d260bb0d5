"""Running any pair estimator over sequences: the one evaluation loop every method uses.

A method is a ``PairEstimator``: given a sequence and index arrays of scan
pairs (previous, current) it returns the relative poses ``T^ = inv(P_prev) *
P_cur`` with covariances and a per-pair ok flag. ``run_sequence`` walks a
sequence (every ``skip``-th scan, at most ``max_steps`` steps), times the
method, substitutes zero motion for a failed step (and counts it) instead of
crashing, and returns a ``metrics.StepResult``. ``evaluate`` runs a method on
sequences; given a folder it writes each sequence's estimates there
(``save_estimates``) as soon as the sequence is done, before any metric runs,
so neither a metric error nor a stop by a signal loses them.
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from gridodom import interrupt
from gridodom.errors import DataFormatError, ValidationError
from gridodom.interrupt import Interrupted
from gridodom.io import atomic_write_bytes
from gridodom.metrics import StepResult, sequence_row, summary_row
from gridodom.scan import Sequence

__all__ = ["Estimates", "PairEstimator", "select_indices", "run_sequence", "evaluate", "Evaluation",
           "save_estimates", "load_estimates", "score"]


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
        interrupt.check()  # a stop whose raise a numba kernel dropped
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
    """A method's results over a set of sequences.

    ``failures``: "sequence: error" of the sequences that could not be run at all (the others are scored);
    ``interrupted``: the run was stopped by a signal and holds the sequences finished before it.
    """

    method: str
    results: list[StepResult]
    rows: list[dict]
    summary: dict
    failures: list[str] = field(default_factory=list)
    interrupted: bool = False


def save_estimates(path, res: StepResult) -> Path:
    """Write one sequence's estimates (poses, covariances, flags, stamps, reference, timings) atomically."""
    arrays = {"est_rel": res.est_rel, "timestamps": np.asarray(res.timestamps, np.float64),
              "flagged": res.flagged, "seconds": np.float64(res.seconds), "cpu_seconds": np.float64(res.cpu_seconds),
              "name": np.array(json.dumps(res.name))}
    if res.ref_poses is not None:
        arrays["ref_poses"] = res.ref_poses
    if res.cov is not None:
        arrays["cov"] = res.cov
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def load_estimates(path) -> StepResult:
    """The ``StepResult`` written by ``save_estimates`` (no pickle: a file from elsewhere cannot run code)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return StepResult(name=json.loads(str(z["name"])), est_rel=z["est_rel"], timestamps=z["timestamps"],
                              ref_poses=z["ref_poses"] if "ref_poses" in z else None,
                              cov=z["cov"] if "cov" in z else None, flagged=z["flagged"],
                              seconds=float(z["seconds"]), cpu_seconds=float(z["cpu_seconds"]))
    except (OSError, ValueError, KeyError) as e:
        raise DataFormatError(f"{path}: not a readable estimates file ({type(e).__name__}: {e})") from e


def evaluate(est: PairEstimator, sequences: list[Sequence], skip: int = 1,
             max_steps: int | None = None, batch_size: int = 256, progress: bool = True,
             log=print, estimates_dir=None) -> Evaluation:
    """Run ``est`` on every sequence and compute the metric rows and the pooled summary.

    With ``estimates_dir`` each sequence's estimates go to ``<estimates_dir>/<name>.npz`` as soon as it
    is done. A sequence that cannot be run is named in ``failures`` and the others are still scored. A
    stop by a signal (``Interrupted``) is raised again with the finished part as its ``partial`` attribute.
    """
    results, failures = [], []
    for s in sequences:
        try:
            res = run_sequence(est, s, skip, max_steps, batch_size, progress, log)
        except Interrupted as e:
            e.partial = score(est.name, results, failures, interrupted=True)
            raise
        except Exception as e:  # noqa: BLE001 - one sequence that cannot run must not lose the others
            failures.append(f"{s.name}: {type(e).__name__}: {e}")
            log(f"{est.name}: {s.name} not evaluated: {type(e).__name__}: {e}")
            continue
        if estimates_dir is not None:
            save_estimates(Path(estimates_dir) / f"{s.name}.npz", res)
        results.append(res)
    return score(est.name, results, failures)


def score(method: str, results: list[StepResult], failures: list[str] | None = None,
          interrupted: bool = False) -> Evaluation:
    """The metric rows and pooled summary of ``results``."""
    rows = [sequence_row(r) for r in results]
    return Evaluation(method, results, rows, summary_row(results, rows), list(failures or []), interrupted)
