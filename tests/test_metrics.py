"""Metrics against hand-computed values, and the evaluation loop's failure handling."""

import json
import time

import numpy as np
import pytest

from gridodom import se2
from gridodom.evaluation import Estimates, evaluate, run_sequence, select_indices
from gridodom.metrics import StepResult, nees, segment_drift, sequence_row, summary_row
from gridodom.report import tum_text, write_evaluation
from tests.synthetic import make_sequence


def straight(n, step=1.0):
    """Reference poses along +x, ``step`` metres apart."""
    p = np.zeros((n + 1, 3))
    p[:, 0] = np.arange(n + 1) * step
    return p


def test_per_step_errors_and_drift_by_hand():
    ref = straight(4)
    est = se2.relative_steps(ref).copy()
    est[:, 0] += 0.1  # every step 10 cm too long
    r = StepResult("s", est, np.arange(5.0), ref)
    row = sequence_row(r)
    assert row["rms_trans_m"] == pytest.approx(0.1)
    assert row["mae_dx_m"] == pytest.approx(0.1) and row["mae_dy_m"] == pytest.approx(0.0)
    # chained position errors 0.1, 0.2, 0.3, 0.4: RMS sqrt(0.3), end 0.4 of a 4 m path = 10 %
    assert row["drift_rms_m"] == pytest.approx(np.sqrt((0.01 + 0.04 + 0.09 + 0.16) / 4))
    assert row["end_trans_m"] == pytest.approx(0.4)
    assert row["end_pct"] == pytest.approx(10.0)
    assert row["fail_rate"] == 0.0
    assert row["path_length_m"] == pytest.approx(4.0)


def test_rotation_error_and_fail_threshold():
    ref = straight(2)
    est = se2.relative_steps(ref).copy()
    est[0, 2] = np.radians(6.0)  # > 5 deg: a failure
    row = sequence_row(StepResult("s", est, np.arange(3.0), ref))
    assert row["rms_rot_deg"] == pytest.approx(np.sqrt(36 / 2))
    assert row["mae_dtheta_deg"] == pytest.approx(3.0)
    assert row["fail_rate"] == pytest.approx(0.5)


def test_segment_drift_by_hand():
    ref = straight(40, 0.5)  # 20 m straight
    est_rel = se2.relative_steps(ref).copy()
    est_rel[:, 0] *= 1.01  # 1 % scale error: 1 % translation drift on any segment
    est = se2.accumulate(ref[0], est_rel)
    t, r, n = segment_drift(ref, est, 10.0)
    assert t == pytest.approx(1.0) and r == pytest.approx(0.0)
    assert n == 3  # starts 0, 10, 20 have 10 m of path after them (start every 10th pose)
    assert np.isnan(segment_drift(ref, est, 50.0)[0])


def test_segment_rotation_drift():
    ref = straight(20, 0.5)
    est_rel = se2.relative_steps(ref).copy()
    est_rel[:, 2] = np.radians(0.1)  # 0.1 deg per 0.5 m = 0.2 deg/m
    est = se2.accumulate(ref[0], est_rel)
    _, r, _ = segment_drift(ref, est, 5.0)
    assert r == pytest.approx(0.2)


def test_nees_by_hand():
    err = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.01]])
    cov = np.stack([np.diag([0.01, 1.0, 1.0]), np.diag([0.01, 0.04, 1e-4])])
    np.testing.assert_allclose(nees(err, cov), [1.0, 2.0])
    bad = np.stack([np.diag([0.01, -1.0, 1.0]), np.full((3, 3), np.nan)])
    assert np.all(np.isnan(nees(err, bad)))


def test_coverage_and_summary_pooling():
    rng = np.random.default_rng(0)
    sig = np.array([0.01, 0.02, 0.005])
    rows, results = [], []
    for k, n in enumerate([300, 100]):
        ref = straight(n, 0.1)
        est = se2.relative_steps(ref) + rng.normal(size=(n, 3)) * sig  # honest covariance
        results.append(StepResult(f"s{k}", est, np.arange(n + 1.0), ref, np.tile(np.diag(sig**2), (n, 1, 1))))
        rows.append(sequence_row(results[-1]))
    summ = summary_row(results, rows)
    assert summ["steps"] == 400
    assert 2.5 < summ["nees_mean"] < 3.5  # small-angle errors: NEES close to chi-square(3)
    assert 0.92 < summ["cov95_coverage"] < 0.98
    all_err = np.concatenate([r.errors() for r in results])
    assert summ["rms_trans_m"] == pytest.approx(np.sqrt(np.mean(np.sum(all_err[:, :2] ** 2, 1))))
    assert summ["drift_rms_m"] == pytest.approx((rows[0]["drift_rms_m"] + rows[1]["drift_rms_m"]) / 2)


def test_tum_lines():
    text = tum_text([1.5], [[1.0, 2.0, np.pi / 2]])
    t, x, y, z, qx, qy, qz, qw = map(float, text.split())
    assert (t, x, y, z, qx, qy) == (1.5, 1.0, 2.0, 0.0, 0.0, 0.0)
    assert qz == pytest.approx(np.sqrt(0.5)) and qw == pytest.approx(np.sqrt(0.5))


def test_select_indices():
    assert select_indices(10, 4).tolist() == [0, 4, 8]
    assert select_indices(10, 1, 3).tolist() == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="skip"):
        select_indices(10, 0)


class Oracle:
    """Returns the reference motion; raises or returns NaN on chosen pairs."""

    name = "oracle"

    def __init__(self, raise_at=(), nan_at=()):
        self.raise_at, self.nan_at = set(raise_at), set(nan_at)

    def estimate(self, seq, prev, cur):
        if self.raise_at & set(cur.tolist()):
            raise RuntimeError("boom")
        poses = se2.relative(seq.poses[prev], seq.poses[cur])
        poses[np.isin(cur, list(self.nan_at))] = np.nan
        return Estimates(poses, np.tile(np.eye(3) * 1e-4, (len(prev), 1, 1)))


def test_evaluation_counts_failures_instead_of_crashing(tmp_path):
    seq = make_sequence(30, beams=60)
    res = run_sequence(Oracle(raise_at={5}, nan_at={9}), seq, batch_size=8, progress=False)
    assert res.flagged.sum() == 2 and res.flagged[4] and res.flagged[8]
    np.testing.assert_array_equal(res.est_rel[4], res.est_rel[3])  # no odometry: the step before's motion
    assert res.extra == {"filled_steps": 2, "filled_with": "the step before's motion"}
    row = sequence_row(res)
    assert row["fail_rate"] == pytest.approx(2 / 29)
    assert row["flagged_rate"] == pytest.approx(2 / 29)


def test_evaluate_and_write_files(tmp_path):
    seqs = [make_sequence(25, beams=60, seed=1, name="a"), make_sequence(20, beams=60, seed=2, name="b")]
    ev = evaluate(Oracle(), seqs, skip=2, progress=False)
    assert ev.summary["rms_trans_m"] < 1e-9 and ev.summary["steps"] == 12 + 9
    write_evaluation(tmp_path, ev, seqs, {"k": 1}, skip=2)
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert doc["method"] == "oracle" and doc["config"] == {"k": 1}
    assert {"cpu", "threads", "device"} <= set(doc["machine"])
    assert [s["name"] for s in doc["sequences"]] == ["a", "b"]
    for key in ("seg10_trans_pct", "nees_mean", "cov95_coverage", "pairs_per_s", "end_pct"):
        assert key in doc["summary"]
    lines = (tmp_path / "trajectories" / "a.tum").read_text().splitlines()
    assert len(lines) == 13
    assert (tmp_path / "trajectories" / "a.ref.tum").exists()
    assert (tmp_path / "trajectories" / "a.png").read_bytes()[:4] == b"\x89PNG"
    assert "| all |" in (tmp_path / "metrics.md").read_text()


def test_cpu_time_per_pair_counts_the_work_of_every_thread():
    from concurrent.futures import ThreadPoolExecutor

    class Busy(Oracle):
        """Spins for ~2 ms of CPU per call on each of two threads."""

        name = "busy"

        def estimate(self, seq, prev, cur):
            def spin():
                t = time.thread_time()
                while time.thread_time() - t < 0.002:
                    pass

            with ThreadPoolExecutor(2) as pool:
                list(pool.map(lambda _: spin(), range(2)))
            return super().estimate(seq, prev, cur)

    seq = make_sequence(9, beams=60)
    ev = evaluate(Busy(), [seq], batch_size=1, progress=False)
    row = ev.rows[0]
    # two threads' worth of CPU per pair, whatever the wall-clock time on a busy machine
    assert row["cpu_ms_per_pair"] >= 3.9 and ev.summary["cpu_ms_per_pair"] == pytest.approx(row["cpu_ms_per_pair"])
    assert np.isfinite(row["ms_per_pair"])


def test_floor_baselines():
    from baselines.simple import RawOdometry, ZeroMotion

    seq = make_sequence(20, beams=60)
    zero = evaluate(ZeroMotion(), [seq], progress=False)
    steps = se2.relative_steps(seq.poses)
    assert zero.summary["rms_trans_m"] == pytest.approx(np.sqrt(np.mean(np.sum(steps[:, :2] ** 2, 1))))
    odo = evaluate(RawOdometry(), [seq], progress=False)  # this sequence has no odometry: all flagged
    assert odo.summary["flagged_rate"] == 1.0


def test_a_step_fails_beyond_either_threshold_or_where_the_method_flagged_it():
    from gridodom.metrics import FAIL_ROT_DEG, FAIL_TRANS_M, failed_steps

    err = np.array([[0.9 * FAIL_TRANS_M, 0.0, 0.0], [0.0, 1.1 * FAIL_TRANS_M, 0.0],
                    [0.0, 0.0, np.radians(1.1 * FAIL_ROT_DEG)], [0.0, 0.0, -np.radians(1.1 * FAIL_ROT_DEG)],
                    [0.0, 0.0, 0.0]])
    assert failed_steps(err).tolist() == [False, True, True, True, False]
    assert failed_steps(err, [False, False, False, False, True]).tolist() == [False, True, True, True, True]
