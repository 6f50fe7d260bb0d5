"""Rasterizer: cell placement, exact inflation, orientation, batching, bad input."""

import cv2
import numpy as np
import pytest

from gridodom.errors import ValidationError
from gridodom.grid import GridSpec
from gridodom.raster import (
    disk_kernel,
    disk_offsets,
    rasterize,
    rasterize_pairs,
    rasterize_points,
)
from tests.synthetic import make_sequence

POINT_SPEC = GridSpec(224, 15.0, 0.0)  # no inflation: one hit, one cell


def test_point_lands_in_known_cell():
    # res = 15 / 224 = 0.066964 m; x = 0.1 -> col floor(7.6 / res) = floor(113.49) = 113,
    # y = 0.2 -> row floor(7.3 / res) = floor(109.01) = 109
    g = rasterize_points([[0.1, 0.2]], POINT_SPEC)
    assert g.dtype == np.uint8 and g.shape == (224, 224)
    assert np.argwhere(g).tolist() == [[109, 113]]


def test_forward_is_right_and_left_is_up():
    g_fwd = rasterize_points([[3.0, 0.01]], POINT_SPEC)
    g_left = rasterize_points([[0.01, 3.0]], POINT_SPEC)
    (r_f, c_f), (r_l, c_l) = np.argwhere(g_fwd)[0], np.argwhere(g_left)[0]
    assert c_f > 112 + 40 and r_f == 111  # +x: to the right of the centre, same row band
    assert r_l < 112 - 40 and c_l == 112  # +y: above the centre (rows grow with -y)


@pytest.mark.parametrize("radius_cells, count", [(0.0, 1), (1.0, 5), (1.5, 9), (2.0, 13), (3.0, 29)])
def test_inflation_footprint_counts_by_hand(radius_cells, count):
    # offsets (dr, dc) with dr^2 + dc^2 <= r^2: r = 2 -> 1 + 4 (d=1) + 4 (d=sqrt2) + 4 (d=2) = 13;
    # r = 3 adds 8 at sqrt5, 4 at sqrt8 and 4 at 3 -> 29
    spec = GridSpec(21, 21.0, radius_cells)  # 1 m cells, so the radius in metres is in cells
    g = rasterize_points([[0.0, 0.0]], spec)  # centre of cell (10, 10)
    assert int(g.sum()) == count
    rows, cols = np.nonzero(g)
    assert np.all((rows - 10) ** 2 + (cols - 10) ** 2 <= radius_cells**2 + 1e-9)
    assert int(disk_kernel(radius_cells).sum()) == count


def test_default_footprint_is_the_robot_radius():
    # 0.2 m / (15/224) m = 2.987 cells, r^2 = 8.92: (2, 2) (d^2 = 8) is in, (3, 0) (d^2 = 9) is out
    spec = GridSpec()
    w = disk_offsets(spec.robot_radius_m / spec.resolution_m)
    assert w.tolist() == [2, 2, 2, 2, 2]  # (2, 2) is 2.83 cells away: the footprint is the 5 x 5 square
    assert int(disk_kernel(spec.robot_radius_m / spec.resolution_m).sum()) == 1 + 4 + 4 + 4 + 8 + 4


def test_matches_opencv_dilation_of_the_hit_image():
    seq = make_sequence(n=3, beams=360, seed=1)
    spec = GridSpec(96, 12.0, 0.3)
    hits = rasterize(seq.ranges, seq.angles, GridSpec(96, 12.0, 0.0))
    kernel = disk_kernel(spec.robot_radius_m / spec.resolution_m)
    grids = rasterize(seq.ranges, seq.angles, spec)
    for h, g in zip(hits, grids):
        assert h.sum() > 50
        np.testing.assert_array_equal(g, cv2.dilate(h, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0))


def test_hit_outside_the_grid_still_inflates_into_it():
    spec = GridSpec(20, 20.0, 2.0)  # 1 m cells, x in [-10, 10)
    g = rasterize_points([[10.5, 0.5]], spec)  # the cell just right of column 19, row 9
    # dc = -1 with dr in -1..1 (d^2 <= 2) and dc = -2 with dr = 0 reach back in: 3 + 1 cells
    assert sorted(map(tuple, np.argwhere(g).tolist())) == [(8, 19), (9, 18), (9, 19), (10, 19)]
    assert rasterize_points([[13.5, 0.5]], spec).sum() == 0


def test_rotated_scan_gives_the_rotated_grid():
    seq = make_sequence(n=2, beams=360, seed=2)
    spec = GridSpec()
    for i in range(2):
        pts = seq.points(i)
        g = rasterize_points(pts, spec)
        # +90 deg maps (x, y) -> (-y, x) exactly: cell (row, col) -> (S - 1 - col, row), i.e. np.rot90
        g90 = rasterize_points(np.stack([-pts[:, 1], pts[:, 0]], 1), spec)
        assert g.sum() > 500
        np.testing.assert_array_equal(np.rot90(g), g90)
    # turning the beams or drawing with a rotated pose gives the same picture, up to points that
    # float rounding moves across a cell border
    g = rasterize(seq.ranges, seq.angles, spec)
    by_angle = rasterize(seq.ranges, seq.angles + np.float32(np.pi / 2), spec)
    by_pose = rasterize(seq.ranges, seq.angles, spec, poses=[0.0, 0.0, np.pi / 2])
    rotated = np.rot90(g, axes=(1, 2))
    assert np.mean(by_angle != rotated) < 1e-3
    assert np.mean(by_pose != rotated) < 1e-3


def test_pose_translation_shifts_whole_cells():
    spec = GridSpec(40, 40.0, 1.0)  # 1 m cells
    seq = make_sequence(n=1, beams=180, seed=3, width=12.0, height=10.0)
    g = rasterize(seq.ranges, seq.angles, spec)[0]
    shifted = rasterize(seq.ranges, seq.angles, spec, poses=[2.0, -1.0, 0.0])[0]
    # +2 m in x: 2 columns right; -1 m in y: 1 row down
    np.testing.assert_array_equal(shifted[1:, 2:], g[:-1, :-2])


def test_batch_equals_one_by_one_and_nan_is_skipped():
    seq = make_sequence(n=5, beams=200, seed=4)
    r = seq.ranges.copy()
    r[:, ::3] = np.nan
    batch = rasterize(r, seq.angles)
    for i in range(5):
        np.testing.assert_array_equal(batch[i], rasterize(r[i], seq.angles[i])[0])
    empty = rasterize(np.full((2, 10), np.nan), np.zeros((2, 10)))
    assert empty.shape == (2, 224, 224) and empty.sum() == 0


def test_pairs_stack_previous_then_current():
    seq = make_sequence(n=4, beams=120, seed=5)
    spec = GridSpec(64, 15.0, 0.2)
    pairs = rasterize_pairs(seq.ranges[:-1], seq.angles[:-1], seq.ranges[1:], seq.angles[1:], spec)
    single = rasterize(seq.ranges, seq.angles, spec)
    assert pairs.shape == (3, 2, 64, 64)
    np.testing.assert_array_equal(pairs[:, 0], single[:-1])
    np.testing.assert_array_equal(pairs[:, 1], single[1:])
    out = np.empty_like(pairs)
    assert rasterize_pairs(seq.ranges[:-1], seq.angles[:-1], seq.ranges[1:], seq.angles[1:], spec, out=out) is not None
    np.testing.assert_array_equal(out, pairs)


def test_bad_input_raises():
    with pytest.raises(ValidationError, match="angles shape"):
        rasterize(np.ones((2, 5)), np.ones((2, 4)))
    with pytest.raises(ValidationError, match="ranges must be"):
        rasterize(np.ones((2, 3, 4)), np.ones((2, 3, 4)))
    with pytest.raises(ValidationError, match="poses"):
        rasterize(np.ones((2, 5)), np.ones((2, 5)), poses=np.ones((3, 3)))
    with pytest.raises(ValidationError, match="first scans"):
        rasterize_pairs(np.ones((2, 5)), np.ones((2, 5)), np.ones((3, 5)), np.ones((3, 5)))
    with pytest.raises(ValidationError, match="out must be"):
        rasterize(np.ones((2, 5)), np.ones((2, 5)), out=np.zeros((2, 10, 10), np.uint8))


def test_pairs_in_several_grids_and_either_layout():
    seq = make_sequence(n=4, beams=150, seed=6)
    wide, near = GridSpec(48, 30.0, 0.2), GridSpec(48, 15.0, 0.2)  # footprints of 0.32 and 0.64 cells: 1 and 5 cells
    r0, a0, r1, a1 = seq.ranges[:-1], seq.angles[:-1], seq.ranges[1:], seq.angles[1:]
    first = rasterize_pairs(r0, a0, r1, a1, [near, wide])
    last = rasterize_pairs(r0, a0, r1, a1, [near, wide], channels_last=True)
    assert first.shape == (3, 4, 48, 48) and last.shape == (3, 48, 48, 4)
    for k, spec in enumerate((near, wide)):
        np.testing.assert_array_equal(first[:, 2 * k], rasterize(r0, a0, spec))
        np.testing.assert_array_equal(first[:, 2 * k + 1], rasterize(r1, a1, spec))
    np.testing.assert_array_equal(last.transpose(0, 3, 1, 2), first)
    with pytest.raises(ValidationError, match="different sizes"):
        rasterize_pairs(r0, a0, r1, a1, [near, GridSpec(32, 30.0, 0.2)])
    with pytest.raises(ValidationError, match="out must be"):
        rasterize_pairs(r0, a0, r1, a1, [near, wide], out=np.empty((3, 4, 48, 48), np.uint8), channels_last=True)
    with pytest.raises(ValidationError, match="poses must be"):
        rasterize_pairs(r0, a0, r1, a1, near, poses=np.zeros((2, 3)))
    with pytest.raises(ValidationError, match="no grid"):
        rasterize_pairs(r0, a0, r1, a1, [])


def test_a_pair_drawn_through_a_pose_is_the_pair_moved_first():
    from gridodom.encoders import GridContextEncoder
    from gridodom.pairs import transform_scans
    seq = make_sequence(n=9, beams=360, seed=3)
    enc = GridContextEncoder(64, 15.0, 0.2, 45.0)
    r0, a0, r1, a1 = seq.ranges[:-1], seq.angles[:-1], seq.ranges[1:], seq.angles[1:]
    poses = np.random.default_rng(0).normal(0.0, 0.5, (8, 3))
    drawn = enc.encode_channels_last(r0, a0, r1, a1, poses)
    assert drawn.shape == (8, 64, 64, 4) and drawn.flags.c_contiguous
    moved = enc.encode(r0, a0, *transform_scans(r1, a1, poses))
    assert moved[:, 1].sum() > 500
    # the same cells but where the moved scan's float32 round trip puts a point across a cell border
    assert np.mean(drawn.transpose(0, 3, 1, 2) != moved) < 1e-4
    np.testing.assert_array_equal(enc.encode_channels_last(r0, a0, r1, a1).transpose(0, 3, 1, 2),
                                  enc.encode(r0, a0, r1, a1))
    lost = poses.copy()
    lost[2] = np.nan  # an estimate gone astray draws nothing of its second scan, and the first as it is
    gone = enc.encode_channels_last(r0, a0, r1, a1, lost)
    assert gone[2, ..., 1::2].sum() == 0
    np.testing.assert_array_equal(gone[2, ..., 0::2], drawn[2, ..., 0::2])
