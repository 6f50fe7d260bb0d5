"""Pair selection, labels, label-exact augmentation and reproducible batching."""

import numpy as np
import pytest

from gridodom import se2
from gridodom.encoders import GridEncoder
from gridodom.errors import ValidationError
from gridodom.grid import GridSpec
from gridodom.pairs import (
    Augment,
    PairLoader,
    PairSet,
    augment_scans,
    consecutive_pairs,
    select_pairs,
)
from gridodom.raster import rasterize
from gridodom.scan import Sequence
from tests.synthetic import make_sequence


def _line_poses(n, step_m=0.2, turn_deg=0.0):
    return se2.accumulate([0.0, 0.0, 0.0], np.tile([step_m, 0.0, np.radians(turn_deg)], (n - 1, 1)))


def test_select_pairs_distance_limit_by_hand():
    # 0.2 m apart: gap 1 -> 0.2 m, gap 2 -> 0.4 m (kept), gap 3 -> 0.6 m (> 0.5, dropped)
    pairs = select_pairs(_line_poses(6), max_gap_frames=5, max_dist_m=0.5)
    assert pairs.tolist() == [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3], [2, 4], [3, 4], [3, 5], [4, 5]]
    # keyframe-like pairs only: at least 0.3 m apart -> the gap-2 pairs (0.4 m)
    far = select_pairs(_line_poses(6), max_gap_frames=5, max_dist_m=0.5, min_dist_m=0.3)
    assert far.tolist() == [[0, 2], [1, 3], [2, 4], [3, 5]]


def test_select_pairs_angle_and_gap_limits():
    poses = se2.accumulate([0, 0, 0], np.tile([0.0, 0.0, np.radians(4.0)], (5, 1)))  # turning 4 deg / scan
    assert len(select_pairs(poses, 5, max_angle_deg=10.0)) == 5 + 4  # gaps 1 (4 deg) and 2 (8 deg)
    assert len(select_pairs(poses, 1)) == 5
    assert consecutive_pairs(4).tolist() == [[0, 1], [1, 2], [2, 3]]
    with pytest.raises(ValidationError):
        select_pairs(poses, 0)


def test_label_is_relative_pose():
    poses = np.array([[1.0, 0.0, np.pi / 2], [1.0, 1.0, np.pi / 2], [0.0, 0.0, 0.0]])
    seq = Sequence("s", np.ones((3, 4)), np.zeros(4), np.arange(3.0), poses=poses)
    ps = PairSet([seq], [np.array([[0, 1], [1, 2]])])
    # from (1, 0) facing +y, the point (1, 1) is 1 m straight ahead
    np.testing.assert_allclose(ps.labels[0], [1.0, 0.0, 0.0], atol=1e-12)
    # from (1, 1) facing +y, the origin is 1 m right (-y) and 1 m behind, heading -90 deg
    np.testing.assert_allclose(ps.labels[1], [-1.0, 1.0, -np.pi / 2], atol=1e-12)


def test_pairset_needs_poses():
    seq = Sequence("s", np.ones((3, 4)), np.zeros(4), np.arange(3.0))
    with pytest.raises(ValidationError, match="no reference poses"):
        PairSet([seq], [np.array([[0, 1]])])


def _points(r, a):
    ok = np.isfinite(r)
    return np.stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])], 1).astype(np.float64)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotation_and_swap_keep_the_label_exact(seed):
    seq = make_sequence(n=8, beams=90, seed=seed)
    ps = PairSet.from_sequences([seq], max_gap_frames=3)
    r0, a0, r1, a1, lab = ps.gather(np.arange(len(ps)))
    aug = Augment(rotate_deg=180.0, swap_prob=0.5)
    rng = np.random.default_rng(seed)
    q0, b0, q1, b1, lab2 = augment_scans(r0, a0, r1, a1, lab, aug, rng)
    swapped = 0
    for k in range(len(lab)):
        sw = not np.array_equal(q0[k], r0[k], equal_nan=True)  # ranges move only when swapped
        swapped += sw
        if sw:
            first, second, label = (r1[k], a1[k]), (r0[k], a0[k]), se2.inverse(lab[k])
        else:
            first, second, label = (r0[k], a0[k]), (r1[k], a1[k]), lab[k]
        phi = float(b0[k][0] - first[1][0])
        rot = np.array([0.0, 0.0, phi])
        # the augmented first scan is the original first scan turned by phi ...
        np.testing.assert_allclose(_points(q0[k], b0[k]), se2.transform_points(rot, _points(*first)),
                                   atol=1e-4)
        # ... and the second mapped by the new label lands where the old label put it, turned by phi
        np.testing.assert_allclose(se2.transform_points(lab2[k], _points(q1[k], b1[k])),
                                   se2.transform_points(rot, se2.transform_points(label, _points(*second))),
                                   atol=1e-4)
    assert 0 < swapped < len(lab)  # both cases were exercised


def test_augmented_pair_still_overlaps_under_its_label():
    # exact scans of one room: drawing the second scan with the label over the first
    # overlaps as well after augmentation as before
    seq = make_sequence(n=6, beams=360, seed=3)
    ps = PairSet.from_sequences([seq], max_gap_frames=3)
    r0, a0, r1, a1, lab = ps.gather(np.arange(len(ps)))
    q0, b0, q1, b1, lab2 = augment_scans(r0, a0, r1, a1, lab, Augment(rotate_deg=180.0, swap_prob=0.5),
                                         np.random.default_rng(0))
    spec = GridSpec(224, 15.0, 0.2)

    def iou(ra, aa, rb, ab, pose):
        g0 = rasterize(ra, aa, spec)
        g1 = rasterize(rb, ab, spec, poses=pose)
        return (g0 & g1).sum(axis=(1, 2)) / (g0 | g1).sum(axis=(1, 2))

    before = iou(r0, a0, r1, a1, lab)
    after = iou(q0, b0, q1, b1, lab2)
    assert before.min() > 0.6
    np.testing.assert_allclose(after, before, atol=0.08)  # cell rounding differs, geometry does not


def test_redrawn_pair_keeps_the_label_exact():
    # scan 1 re-drawn through an estimate off by the residual: mapped by the new label (the
    # residual) its points land where the old label put the original ones, for any residual
    seq = make_sequence(n=12, beams=90, seed=4)
    ps = PairSet.from_sequences([seq], max_gap_frames=6)
    r0, a0, r1, a1, lab = ps.gather(np.arange(len(ps)))
    aug = Augment(redraw_prob=0.6, redraw_m=0.3, redraw_deg=10.0)
    q0, b0, q1, b1, lab2 = augment_scans(r0, a0, r1, a1, lab, aug, np.random.default_rng(5))
    np.testing.assert_array_equal(q0, r0)
    redrawn = np.any(np.abs(lab2 - lab) > 1e-9, axis=1)
    assert 0.3 < redrawn.mean() < 0.9
    assert np.abs(lab2[redrawn, :2]).max() <= 0.3 and np.abs(lab2[redrawn, 2]).max() <= np.radians(10.0)
    for k in range(len(lab)):
        np.testing.assert_allclose(se2.transform_points(lab2[k], _points(q1[k], b1[k])),
                                   se2.transform_points(lab[k], _points(r1[k], a1[k])), atol=1e-4)


def test_a_source_redraws_by_its_own_probability():
    seqs = [make_sequence(n=10, beams=60, seed=s, name=f"s{s}") for s in range(2)]
    a, b = PairSet.from_sequences(seqs[:1], 3), PairSet.from_sequences(seqs[1:], 3)
    b.redraw = np.ones(len(b))  # every pair of b re-drawn, a's by the Augment's probability (0)
    ps = PairSet.concat([a, b], [1.0, 1.0])
    aug = Augment(redraw_m=0.2, redraw_deg=5.0)
    _, _, _, _, lab = ps.augmented(np.arange(len(ps)), aug, np.random.default_rng(0))
    moved = np.any(np.abs(lab - ps.labels) > 1e-9, axis=1)
    assert not moved[: len(a)].any() and moved[len(a):].all()
    # the target statistics see the residuals too: tiny ones for b's pairs
    mean, std = b.label_stats(Augment(redraw_m=0.001, redraw_deg=0.01))
    assert np.all(np.abs(mean) < 0.001) and np.all(std < 0.001)
    assert np.abs(b.labels[:, :2]).max() > 0.01  # against labels that do move
    b.redraw_scale = np.tile([0.002, 0.05], (len(b), 1))  # b's own residual bounds: 2 mm, 0.05 deg
    ps = PairSet.concat([a, b], [1.0, 1.0])
    _, _, _, _, lab = ps.augmented(np.arange(len(ps)), Augment(redraw_m=0.2, redraw_deg=5.0), np.random.default_rng(1))
    assert np.abs(lab[len(a):, :2]).max() <= 0.002 and np.abs(lab[len(a):, 2]).max() <= np.radians(0.05)


def test_dropout_and_noise_touch_only_ranges():
    seq = make_sequence(n=4, beams=100, seed=0)
    ps = PairSet.consecutive([seq])
    r0, a0, r1, a1, lab = ps.gather([0, 1, 2])
    q0, b0, q1, b1, lab2 = augment_scans(r0, a0, r1, a1, lab, Augment(beam_dropout=0.5, range_noise_m=0.01),
                                         np.random.default_rng(1))
    np.testing.assert_array_equal(lab2, lab)
    np.testing.assert_array_equal(b0, a0)
    lost = np.isnan(q0) & np.isfinite(r0)
    assert 0 < lost.mean() < 0.5
    both = np.isfinite(q0) & np.isfinite(r0)
    d = q0[both] - r0[both]
    assert 0.005 < d.std() < 0.015


def _loader(seed=0, rank=0, world=1, batch=8):
    seqs = [make_sequence(n=20, beams=90, seed=s, name=f"s{s}") for s in range(2)]
    ps = PairSet.from_sequences(seqs, 2)
    enc = GridEncoder(32, 15.0, 0.2)
    return PairLoader(ps, enc, batch, seed, Augment(180.0, 0.5, 0.1, 0.01), pairs_per_epoch=40,
                      rank=rank, world_size=world)


def test_loader_is_reproducible_from_the_seed():
    def batches(loader, epoch, start=0):
        return [(x.copy(), y.copy()) for x, y in loader.epoch(epoch, start)]

    a, b, c = batches(_loader(0), 0), batches(_loader(0), 0), batches(_loader(1), 0)
    assert len(a) == 5  # 40 pairs / 8
    for (xa, ya), (xb, yb) in zip(a, b):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ya, yb)
    assert not np.array_equal(a[0][1], c[0][1])
    # resuming at step 3 gives steps 3 and 4 unchanged; another epoch differs
    tail = batches(_loader(0), 0, start=3)
    np.testing.assert_array_equal(tail[0][0], a[3][0])
    assert not np.array_equal(batches(_loader(0), 1)[0][1], a[0][1])


def test_ranks_share_one_global_batch():
    full = [(x.copy(), y.copy()) for x, y in _loader(0, 0, 1).epoch(0)]
    r0 = [(x.copy(), y.copy()) for x, y in _loader(0, 0, 2).epoch(0)]
    r1 = [(x.copy(), y.copy()) for x, y in _loader(0, 1, 2).epoch(0)]
    for (xf, yf), (x0, y0), (x1, y1) in zip(full, r0, r1):
        np.testing.assert_array_equal(xf[0::2], x0)
        np.testing.assert_array_equal(xf[1::2], x1)
        np.testing.assert_array_equal(yf[0::2], y0)
        np.testing.assert_array_equal(yf[1::2], y1)
    with pytest.raises(ValidationError, match="divisible"):
        _loader(0, 0, 3)


def test_label_stats_standardise_the_augmented_labels():
    seq = make_sequence(n=30, beams=60, seed=0, step_m=0.1)
    ps = PairSet.from_sequences([seq], 2)
    mean, std = ps.label_stats()
    np.testing.assert_allclose(mean, ps.labels.mean(0))
    assert mean[0] > 0.1  # driving forwards
    m2, s2 = ps.label_stats(Augment(rotate_deg=180.0, swap_prob=0.5))
    assert abs(m2[0]) < 0.3 * mean[0]  # rotation and swap centre dx ...
    assert abs(s2[0] - s2[1]) < 0.2 * s2[0]  # ... and make x and y alike


def test_concat_draws_each_source_by_its_weight():
    big = PairSet.from_sequences([make_sequence(n=200, beams=90, seed=1)], max_gap_frames=1)
    small = PairSet.from_sequences([make_sequence(n=20, beams=60, seed=2)], max_gap_frames=1)
    mixed = PairSet.concat([big, small], [1.0, 1.0])
    assert len(mixed) == len(big) + len(small) and len(mixed.sequences) == 2
    np.testing.assert_array_equal(mixed.labels[len(big):], small.labels)
    assert set(mixed.index[len(big):, 0]) == {1}
    loader = PairLoader(mixed, GridEncoder(32, 15.0, 0.2), batch_size=8, seed=0, pairs_per_epoch=4000)
    order = loader.order(0)
    share = np.mean(order >= len(big))  # 19 pairs weigh as much as 199
    assert 0.45 < share < 0.55
    r0, a0, r1, a1, labels = mixed.gather(order[:16])
    assert r0.shape[1] == 90 and np.all(np.isfinite(labels))
    assert PairSet.concat([big, small]).weights is None  # no weights: every pair alike, the old order
    with pytest.raises(ValidationError, match="weights"):
        PairSet.concat([big, small], [1.0, -1.0])
