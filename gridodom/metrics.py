"""Odometry metrics, defined once and used by every method (docs/design.md, "Metrics").

For reference poses ``P_0..P_N`` with ``T_i = inv(P_{i-1}) * P_i`` and
estimates ``T^_1..T^_N``:

- per-step error ``E_i = inv(T_i) * T^_i``: RMS of ``|E_i.xy|`` (m) and
  ``|E_i.theta|`` (deg), mean absolute dx / dy / dtheta (the second paper's MAE),
  failure rate (flagged by the method, or > 0.2 m, or > 5 deg error);
- drift: ``P^_0 = P_0``, ``P^_i = P^_{i-1} * T^_i``; RMS over the trajectory
  and the value at its end of the position and heading errors (the first
  paper's Table 2), the end error also as % of path length;
- segment drift (Geiger et al., "Are we ready for autonomous driving? The KITTI
  vision benchmark suite", CVPR 2012, scaled to indoor paths): for segments of
  2, 5, 10, 20 m of reference path starting every 10th pose, the error of the
  estimated relative pose over the segment, in % of its length and deg/m;
- covariance honesty: mean NEES ``E_i^T inv(Sigma_i) E_i`` (ideal 3) and the
  share of steps inside the 95 % ellipse (chi-square, 3 dof: 7.815), over the
  steps whose covariance is usable; singular or non-finite covariances are
  counted (``cov_degenerate_steps``), not scored.

Everything takes arrays and returns numbers; no file is opened here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gridodom import se2
from gridodom.errors import ValidationError

__all__ = [
    "SEGMENT_LENGTHS_M",
    "FAIL_TRANS_M",
    "FAIL_ROT_DEG",
    "CHI2_3DOF_95",
    "StepResult",
    "step_errors",
    "failed_steps",
    "chain",
    "segment_drift",
    "nees",
    "degenerate_covariances",
    "COV_RCOND",
    "sequence_row",
    "summary_row",
    "ROW_KEYS",
]

SEGMENT_LENGTHS_M = (2.0, 5.0, 10.0, 20.0)
SEGMENT_START_EVERY = 10
FAIL_TRANS_M = 0.2
FAIL_ROT_DEG = 5.0
CHI2_3DOF_95 = 7.815

ROW_KEYS = (
    "name", "steps", "path_length_m", "rms_trans_m", "rms_rot_deg", "mae_dx_m", "mae_dy_m",
    "mae_dtheta_deg", "fail_rate", "flagged_rate", "drift_rms_m", "drift_rms_deg", "end_trans_m",
    "end_rot_deg", "end_pct",
    *[f"seg{int(L)}_{k}" for L in SEGMENT_LENGTHS_M for k in ("trans_pct", "rot_deg_per_m")],
    "nees_mean", "cov95_coverage", "cov_degenerate_steps", "ms_per_pair", "pairs_per_s", "cpu_ms_per_pair",
)


@dataclass
class StepResult:
    """What running one method over one sequence produced.

    est_rel:  (N, 3) estimated relative poses T^_i (for a step the method
              flagged as failed, the runner fills in the odometry or the step before)
    ref_poses:(N + 1, 3) reference poses P_0..P_N, or None
    cov:      (N, 3, 3) covariances of T^_i, or None if the method gives none
    flagged:  (N,) bool, steps the method itself reported as failed
    timestamps: (N + 1,) seconds
    seconds:  wall time spent estimating all N steps
    cpu_seconds: CPU time of the process (all its threads) over the same calls
    """

    name: str
    est_rel: np.ndarray
    timestamps: np.ndarray
    ref_poses: np.ndarray | None = None
    cov: np.ndarray | None = None
    flagged: np.ndarray | None = None
    seconds: float = float("nan")
    cpu_seconds: float = float("nan")
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.est_rel)
        self.est_rel = se2.as_pose(self.est_rel, f"{self.name}: est_rel").reshape(n, 3)
        if not np.all(np.isfinite(self.est_rel)):
            raise ValidationError(f"{self.name}: est_rel has non-finite values; flag those steps instead")
        if self.ref_poses is not None and np.shape(self.ref_poses) != (n + 1, 3):
            raise ValidationError(f"{self.name}: ref_poses shape {np.shape(self.ref_poses)} != {(n + 1, 3)}")
        if self.cov is not None and np.shape(self.cov) != (n, 3, 3):
            raise ValidationError(f"{self.name}: cov shape {np.shape(self.cov)} != {(n, 3, 3)}")
        if self.flagged is None:
            self.flagged = np.zeros(n, bool)
        self.flagged = np.asarray(self.flagged, bool)

    @property
    def steps(self) -> int:
        return len(self.est_rel)

    def est_poses(self) -> np.ndarray:
        """The chained estimate P^_0..P^_N, starting at the reference P_0 (or the origin)."""
        start = self.ref_poses[0] if self.ref_poses is not None else se2.identity()
        return se2.accumulate(start, self.est_rel)

    def errors(self) -> np.ndarray:
        """(N, 3) per-step errors E_i; requires reference poses."""
        if self.ref_poses is None:
            raise ValidationError(f"{self.name}: no reference poses, no errors")
        return step_errors(se2.relative_steps(self.ref_poses), self.est_rel)


def step_errors(ref_rel, est_rel) -> np.ndarray:
    """``E_i = inv(T_i) * T^_i``: (N, 3), (N, 3) -> (N, 3)."""
    return se2.relative(ref_rel, est_rel)


def failed_steps(err, flagged=None) -> np.ndarray:
    """(N,) bool: the steps whose error ``err`` (N, 3) is more than ``FAIL_TRANS_M`` or ``FAIL_ROT_DEG`` off, or
    that the method ``flagged`` (N,) itself."""
    err = np.asarray(err, np.float64).reshape(-1, 3)
    fail = (np.linalg.norm(err[:, :2], axis=1) > FAIL_TRANS_M) | (np.degrees(np.abs(err[:, 2])) > FAIL_ROT_DEG)
    return fail if flagged is None else fail | np.asarray(flagged, bool)


def chain(start, est_rel) -> np.ndarray:
    """``P^_0 = start``, ``P^_i = P^_{i-1} * T^_i``: (N + 1, 3)."""
    return se2.accumulate(start, est_rel)


def segment_drift(ref_poses, est_poses, length_m: float, start_every: int = SEGMENT_START_EVERY):
    """Mean relative error over segments of ``length_m`` of reference path.

    Returns (translation % of length, rotation deg per m, number of segments);
    NaN figures when the path is shorter than ``length_m``.
    """
    ref = np.asarray(ref_poses, np.float64)
    est = np.asarray(est_poses, np.float64)
    dist = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ref[:, :2], axis=0), axis=1))])
    starts = np.arange(0, len(ref), start_every)
    ends = np.searchsorted(dist, dist[starts] + length_m, side="left")
    ok = ends < len(ref)
    starts, ends = starts[ok], ends[ok]
    if len(starts) == 0:
        return float("nan"), float("nan"), 0
    ref_seg = se2.relative(ref[starts], ref[ends])
    est_seg = se2.relative(est[starts], est[ends])
    err = se2.relative(ref_seg, est_seg)
    # KITTI divides by the nominal segment length, not the (slightly longer) actual one
    trans = np.linalg.norm(err[:, :2], axis=1) / length_m * 100.0
    rot = np.degrees(np.abs(err[:, 2])) / length_m
    return float(trans.mean()), float(rot.mean()), int(len(starts))


COV_RCOND = 1e-12  # smallest eigenvalue over the largest below which a covariance counts as singular


def degenerate_covariances(cov) -> np.ndarray:
    """(N,) bool: covariances that are non-finite, not positive definite, or singular to ``COV_RCOND``."""
    cov = np.asarray(cov, np.float64).reshape(-1, 3, 3)
    bad = ~np.all(np.isfinite(cov.reshape(len(cov), -1)), axis=1)
    ok = ~bad
    if ok.any():
        eig = np.linalg.eigvalsh(0.5 * (cov[ok] + np.swapaxes(cov[ok], 1, 2)))
        bad[ok] = ~((eig[:, 0] > COV_RCOND * eig[:, -1]) & (eig[:, -1] > 0))
    return bad


def nees(errors, cov):
    """Per-step NEES ``E^T inv(Sigma) E`` for (N, 3) errors and (N, 3, 3) covariances.

    Computed through the eigendecomposition of the symmetrised Sigma, so it
    never raises; a step whose covariance is degenerate (see
    ``degenerate_covariances``) or whose error is non-finite gets NaN.
    """
    errors = np.asarray(errors, np.float64).reshape(-1, 3)
    cov = np.asarray(cov, np.float64).reshape(-1, 3, 3)
    out = np.full(len(errors), np.nan)
    good = ~degenerate_covariances(cov) & np.all(np.isfinite(errors), axis=1)
    if good.any():
        w, v = np.linalg.eigh(0.5 * (cov[good] + np.swapaxes(cov[good], 1, 2)))
        z = np.einsum("nji,nj->ni", v, errors[good])  # the error in the eigenbasis
        out[good] = np.sum(z**2 / w, axis=1)
    return out


def _rms(x) -> float:
    x = np.asarray(x, np.float64)
    return float(np.sqrt(np.mean(x**2))) if len(x) else float("nan")


def _step_stats(err: np.ndarray, flagged: np.ndarray, cov: np.ndarray | None) -> dict:
    """Figures over pooled steps: the part of a row that pools, not averages."""
    trans = np.linalg.norm(err[:, :2], axis=1)
    rot_deg = np.degrees(np.abs(err[:, 2]))
    fail = failed_steps(err, flagged)
    row = {
        "rms_trans_m": _rms(trans),
        "rms_rot_deg": _rms(rot_deg),
        "mae_dx_m": float(np.mean(np.abs(err[:, 0]))) if len(err) else float("nan"),
        "mae_dy_m": float(np.mean(np.abs(err[:, 1]))) if len(err) else float("nan"),
        "mae_dtheta_deg": float(np.mean(rot_deg)) if len(err) else float("nan"),
        "fail_rate": float(np.mean(fail)) if len(err) else float("nan"),
        "flagged_rate": float(np.mean(flagged)) if len(err) else float("nan"),
        "nees_mean": float("nan"),
        "cov95_coverage": float("nan"),
        "cov_degenerate_steps": 0,
    }
    if cov is not None:
        use = ~flagged
        row["cov_degenerate_steps"] = int(degenerate_covariances(cov[use]).sum())
        q = nees(err[use], cov[use])
        q = q[np.isfinite(q)]
        if len(q):
            row["nees_mean"] = float(np.mean(q))
            row["cov95_coverage"] = float(np.mean(q <= CHI2_3DOF_95))
    return row


def _guarded(row: dict, metric: str, fn) -> None:
    """``row.update(fn())``; an error names the metric in ``row["metric_errors"]`` instead of losing the row."""
    try:
        row.update(fn())
    except Exception as e:  # noqa: BLE001 - the estimates are scored by the metrics that can be computed
        row.setdefault("metric_errors", []).append(f"{metric}: {type(e).__name__}: {e}")


def _drift(ref: np.ndarray, est: np.ndarray, path: float) -> dict:
    pos_err = np.linalg.norm(est[:, :2] - ref[:, :2], axis=1)
    head_err = np.degrees(np.abs(se2.wrap_angle(est[:, 2] - ref[:, 2])))
    return {"drift_rms_m": _rms(pos_err[1:]), "drift_rms_deg": _rms(head_err[1:]),
            "end_trans_m": float(pos_err[-1]), "end_rot_deg": float(head_err[-1]),
            "end_pct": float(100.0 * pos_err[-1] / path) if path > 0 else float("nan")}


def _segments(ref: np.ndarray, est: np.ndarray) -> dict:
    row = {}
    for L in SEGMENT_LENGTHS_M:
        t, r, _ = segment_drift(ref, est, L)
        row[f"seg{int(L)}_trans_pct"] = t
        row[f"seg{int(L)}_rot_deg_per_m"] = r
    return row


def sequence_row(res: StepResult) -> dict:
    """The docs/design.md metrics ROW of one sequence (NaN where a figure is undefined).

    A metric that raises leaves its figures NaN and is named in ``metric_errors``.
    """
    row: dict = {k: float("nan") for k in ROW_KEYS}
    row["name"] = res.name
    row["steps"] = res.steps
    if np.isfinite(res.seconds) and res.steps:
        row["ms_per_pair"] = 1000.0 * res.seconds / res.steps
        row["pairs_per_s"] = res.steps / res.seconds if res.seconds > 0 else float("nan")
    if np.isfinite(res.cpu_seconds) and res.steps:
        row["cpu_ms_per_pair"] = 1000.0 * res.cpu_seconds / res.steps
    if res.ref_poses is None or res.steps == 0:
        row["path_length_m"] = float("nan")
        return row
    ref = res.ref_poses
    path = float(np.linalg.norm(np.diff(ref[:, :2], axis=0), axis=1).sum())
    row["path_length_m"] = path
    _guarded(row, "per-step errors", lambda: _step_stats(res.errors(), res.flagged, res.cov))
    est = res.est_poses()
    _guarded(row, "drift", lambda: _drift(ref, est, path))
    _guarded(row, "segment drift", lambda: _segments(ref, est))
    return row


def summary_row(results: list[StepResult], rows: list[dict] | None = None) -> dict:
    """Pool all steps of all sequences (RMS over pooled steps); drift figures averaged."""
    rows = rows if rows is not None else [sequence_row(r) for r in results]
    out: dict = {k: float("nan") for k in ROW_KEYS}
    out["name"] = "all"
    out["steps"] = int(sum(r.steps for r in results))
    with_ref = [r for r in results if r.ref_poses is not None and r.steps]
    if with_ref:
        err = np.concatenate([r.errors() for r in with_ref])
        flagged = np.concatenate([r.flagged for r in with_ref])
        cov = None
        if all(r.cov is not None for r in with_ref):
            cov = np.concatenate([r.cov for r in with_ref])
        _guarded(out, "per-step errors", lambda: _step_stats(err, flagged, cov))
        out["path_length_m"] = float(sum(row["path_length_m"] for row in rows if np.isfinite(row["path_length_m"])))
    errors = [f"{row['name']}: {e}" for row in rows for e in row.get("metric_errors", [])]
    if errors:
        out["metric_errors"] = [*out.get("metric_errors", []), *errors]
    averaged = [k for k in ROW_KEYS if k.startswith(("drift_", "end_", "seg"))]
    for k in averaged:
        vals = np.array([row[k] for row in rows], np.float64)
        vals = vals[np.isfinite(vals)]
        out[k] = float(vals.mean()) if len(vals) else float("nan")
    seconds = sum(r.seconds for r in results if np.isfinite(r.seconds))
    if out["steps"] and seconds > 0:
        out["ms_per_pair"] = 1000.0 * seconds / out["steps"]
        out["pairs_per_s"] = out["steps"] / seconds
    cpu = [r.cpu_seconds for r in results]
    if out["steps"] and all(np.isfinite(cpu)):
        out["cpu_ms_per_pair"] = 1000.0 * sum(cpu) / out["steps"]
    return out
