"""The scan-agreement check of the network's keyframe search: which points count, and that it can tell."""

from pathlib import Path

import numpy as np
import pytest

from data_tools.readers import read_input
from gridodom import se2
from gridodom.agreement import field_of_view, scan_agreement
from gridodom.errors import ValidationError
from tests.synthetic import raycast, room_segments

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "aces-corrected.log.gz"


@pytest.mark.parametrize("offset", [0.0, np.pi, -2.5])
def test_the_field_of_view_is_found_whatever_the_angle_convention(offset):
    a = np.radians(np.arange(-90.0, 90.5, 1.0)) + offset  # a 180 deg scanner turned by offset
    wrapped = np.mod(a, 2 * np.pi)  # stored in [0, 2 pi)
    for angles in (a, wrapped, np.r_[wrapped, np.nan]):
        start, width = field_of_view(angles)
        assert width == pytest.approx(np.pi, abs=1e-9)
        assert np.cos(start - (offset - np.pi / 2)) == pytest.approx(1.0)
    assert field_of_view(np.radians(np.arange(0.0, 360.0, 1.0)))[1] == pytest.approx(np.radians(359.0))


def _pair(truth, fov_deg=180.0, seed=1):
    segs = room_segments(12.0, 4.0, seed=seed, n_boxes=6)  # a corridor-like room with clutter
    angles = np.radians(np.linspace(-fov_deg / 2, fov_deg / 2, 181))
    r0 = raycast([0.0, 0.0, 0.0], angles, segs)
    r1 = raycast(truth, angles, segs)
    r0, r1 = (np.where(np.isfinite(r), r, np.nan)[None] for r in (r0, r1))
    return r0, angles[None], r1, angles[None]


def test_the_true_pose_agrees_best_and_unseen_points_do_not_count():
    truth = np.array([1.0, 0.1, np.radians(10.0)])
    r0, a0, r1, a1 = _pair(truth)
    cands = np.array([truth, [0.1, 0.1, np.radians(10.0)], [1.0, 0.1, np.radians(-20.0)], [0.0, 0.0, 0.0]])
    got = scan_agreement(r0, a0, r1, a1, cands[:, None])[:, 0]
    assert got[0] > 0.9  # exact rays: all but the points one scan sees around a box the other does not
    assert got[0] > got[1:].max() + 0.1
    # the walls beside the first scan that the second, a metre on and looking ahead, cannot see: counted
    # against the truth they would take a good share of its points
    p0 = np.column_stack([r0[0] * np.cos(a0[0]), r0[0] * np.sin(a0[0])])[np.isfinite(r0[0])]
    p1 = np.column_stack([r1[0] * np.cos(a1[0]), r1[0] * np.sin(a1[0])])[np.isfinite(r1[0])]
    d = np.linalg.norm(se2.transform_points(se2.inverse(truth), p0)[:, None] - p1[None], axis=2).min(1)
    assert np.mean(d < 0.2) < got[0] - 0.1


def test_agreement_survives_empty_scans_and_rejects_bad_shapes():
    r0, a0, r1, a1 = _pair(np.array([0.5, 0.0, 0.0]))
    empty = np.full_like(r1, np.nan)
    assert scan_agreement(r0, a0, empty, a1, np.zeros((2, 1, 3))).tolist() == [[0.0], [0.0]]
    with pytest.raises(ValidationError, match="poses"):
        scan_agreement(r0, a0, r1, a1, np.zeros((1, 3)))


def _reference_agreement(ranges0, angles0, ranges1, angles1, poses, tol_m=0.2):
    """The rule of scan_agreement written plainly (a KD-tree per scan, numpy visibility): what the kernel must give."""
    from scipy.spatial import cKDTree

    out = np.zeros(poses.shape[:2])
    for j in range(len(ranges0)):
        pts = []
        for r, a in ((ranges0[j], angles0[j]), (ranges1[j], angles1[j])):
            ok = np.isfinite(r) & np.isfinite(a) & (r > 0)
            rr, aa = r[ok].astype(np.float64), a[ok].astype(np.float64)
            pts.append((np.column_stack([rr * np.cos(aa), rr * np.sin(aa)]), rr.max(), field_of_view(a)))
        (p0, far0, (s0, w0)), (p1, far1, (s1, w1)) = pts
        for i, pose in enumerate(poses[:, j]):
            q1, q0 = se2.transform_points(pose, p1), se2.transform_points(se2.inverse(pose), p0)
            v1 = q1[(np.mod(np.arctan2(q1[:, 1], q1[:, 0]) - s0, 2 * np.pi) <= w0) & (np.hypot(*q1.T) <= far0)]
            v0 = q0[(np.mod(np.arctan2(q0[:, 1], q0[:, 0]) - s1, 2 * np.pi) <= w1) & (np.hypot(*q0.T) <= far1)]
            if len(v1) + len(v0):
                d1 = cKDTree(p0).query(v1, distance_upper_bound=tol_m)[0] if len(v1) else np.zeros(0)
                d0 = cKDTree(p1).query(v0, distance_upper_bound=tol_m)[0] if len(v0) else np.zeros(0)
                out[i, j] = (np.sum(d1 < tol_m) + np.sum(d0 < tol_m)) / (len(v1) + len(v0))
    return out


def test_the_kernel_agrees_with_a_plain_kd_tree_count_on_real_scans():
    """aces (a 180 deg SICK): consecutive pairs under the reference step, near it, and far from it."""
    seq = read_input(SAMPLE)[0]
    idx = np.arange(0, 40, 4)
    r0, a0, r1, a1 = seq.ranges[idx], seq.angles[idx], seq.ranges[idx + 1], seq.angles[idx + 1]
    rng = np.random.default_rng(0)
    truth = se2.relative(seq.poses[idx], seq.poses[idx + 1])
    poses = np.stack([truth, truth + rng.normal(0, [0.05, 0.05, 0.02], truth.shape),
                      truth + rng.normal(0, [1.0, 1.0, 0.5], truth.shape)])
    got = scan_agreement(r0, a0, r1, a1, poses)
    np.testing.assert_allclose(got, _reference_agreement(r0, a0, r1, a1, poses), atol=1e-12)
    assert np.all(got[0] > got[2])  # the true step agrees better than one a metre off
    with pytest.raises(ValidationError, match="tol_m must be finite and > 0"):
        scan_agreement(r0, a0, r1, a1, poses, tol_m=0.0)
