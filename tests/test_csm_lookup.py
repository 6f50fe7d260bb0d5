"""The CSM's likelihood field and max pyramid, on tiny grids worked out by hand."""

import numpy as np
import pytest

from baselines.csm.lookup import QMAX, build_likelihood_field, max_pyramid, reference_segments
from gridodom.errors import ValidationError


def _one_point_field(p=(0.02, -0.03)):
    # res 0.1, sigma 0.1, cutoff 2.5 sigma = 0.25 m; the margin (0.25 + 0.1) puts the
    # point at the centre of cell (3, 3)
    return build_likelihood_field(np.array([p]), resolution_m=0.1, sigma_m=0.1, pad_cells=0,
                                  cutoff_sigmas=2.5)


def test_single_point_values_by_hand():
    f = _one_point_field()
    assert f.table.shape == (7, 7)
    t = f.table.astype(int)
    assert t[3, 3] == QMAX
    # one cell away: d = 0.1 = sigma -> QMAX * exp(-1/2) = 19874.2
    assert t[3, 4] == t[3, 2] == t[2, 3] == t[4, 3] == 19874
    # diagonal: d^2 = 0.02 -> QMAX * exp(-1) = 12054.3
    assert t[2, 2] == t[4, 4] == 12054
    # two cells: d = 0.2 <= 0.25 -> QMAX * exp(-2) = 4434.53, rounded to 4435
    assert t[3, 5] == 4435
    # (2, 1) cells away: d^2 = 0.05 <= 0.0625 -> QMAX * exp(-2.5) = 2689.68
    assert t[1, 2] == t[5, 4] == 2690
    # three cells (0.3 m) is beyond the cutoff
    assert t[3, 6] == 0 and t[0, 3] == 0
    assert t.sum() == t.T.sum()  # symmetric about the point


def test_orientation_matches_gridspec():
    f = _one_point_field()
    # +x is +column, +y is -row, through the GridSpec conventions
    assert f.lookup(np.array([[0.02, -0.03]]))[0] == QMAX
    assert f.lookup(np.array([[0.12, -0.03]]))[0] == f.table[3, 4]
    r, c = f.spec.cell_index(np.array([0.02, 0.07]), f.centre)
    assert (int(r), int(c)) == (2, 3)
    rc = f.metres_to_cells(np.array([0.02, -0.03]))
    np.testing.assert_allclose(rc, [3.5, 3.5])
    np.testing.assert_allclose(f.cells_to_metres(rc), [0.02, -0.03])
    # the affine the kernels use is GridSpec's map
    xy = np.array([[1.3, -2.7], [0.0, 0.5]])
    np.testing.assert_allclose(xy @ f.affine[:, :2].T + f.affine[:, 2], f.metres_to_cells(xy))


def test_segments_join_close_points_only():
    p = np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 0.0]])
    s = reference_segments(p, max_gap_m=0.2)
    assert s.shape == (2, 4)
    np.testing.assert_allclose(s[0], [0.0, 0.0, 0.1, 0.0])
    np.testing.assert_allclose(s[1], [1.0, 0.0, 1.0, 0.0])  # the lone point
    assert reference_segments(p, 0.0).shape == (3, 4)


def test_segment_fills_between_points():
    p = np.array([[0.0, 0.0], [1.0, 0.0]])
    joined = build_likelihood_field(p, 0.05, 0.05, segment_max_gap_m=1.5)
    beads = build_likelihood_field(p, 0.05, 0.05, segment_max_gap_m=0.0)
    mid = np.array([[0.5, 0.0]])
    assert joined.lookup(mid)[0] > 0.85 * QMAX  # the cell centre is within half a cell of the line
    assert beads.lookup(mid)[0] == 0


def test_polyline_render_equals_segments():
    from baselines.csm.lookup import _render, _value_lut

    rng = np.random.default_rng(0)
    p = np.cumsum(rng.uniform(-0.2, 0.2, size=(60, 2)), axis=0)
    f = build_likelihood_field(p, 0.05, 0.04, pad_cells=3, segment_max_gap_m=0.15)
    segs = reference_segments(p, 0.15)
    rc = np.concatenate([f.metres_to_cells(segs[:, :2]), f.metres_to_cells(segs[:, 2:])], axis=1)
    t = _render(np.zeros_like(f.table), rc, 0.04 / 0.05, 3 * 0.04 / 0.05, _value_lut(3.0))
    assert 0 < len(segs) < 2 * len(p)
    np.testing.assert_array_equal(t, f.table)


def test_pad_adds_zero_margin():
    f0 = _one_point_field()
    f5 = build_likelihood_field(np.array([[0.02, -0.03]]), 0.1, 0.1, pad_cells=5, cutoff_sigmas=2.5)
    assert f5.table.shape == (17, 17)
    np.testing.assert_array_equal(f5.table[5:12, 5:12], f0.table)
    assert f5.table.sum() == f0.table.sum()


def test_max_pyramid_against_brute_force():
    rng = np.random.default_rng(1)
    t = rng.integers(0, 1000, size=(13, 9)).astype(np.uint16)
    pyr = max_pyramid(t, 4)
    np.testing.assert_array_equal(pyr[0], t)
    for h in range(4):
        s = 1 << h
        for r in range(13):
            for c in range(9):
                assert pyr[h, r, c] == t[r:r + s, c:c + s].max()


def test_bad_input_raises():
    with pytest.raises(ValidationError, match="points"):
        build_likelihood_field(np.zeros((3, 3)), 0.05, 0.05)
    with pytest.raises(ValidationError, match="no finite"):
        build_likelihood_field(np.full((2, 2), np.nan), 0.05, 0.05)
    with pytest.raises(ValidationError, match="too large"):
        build_likelihood_field(np.array([[0.0, 0.0], [500.0, 500.0]]), 0.01, 0.05)


def test_box_max_levels_against_brute_force():
    from baselines.csm.lookup import box_max_levels

    rng = np.random.default_rng(2)
    for shape in [(13, 9), (4, 30), (30, 3), (1, 1)]:
        t = rng.integers(0, 1000, size=shape).astype(np.uint16)
        for reuse in (False, True):
            lev, sizes = box_max_levels(t, [3, 5, 12, 24, 40], reuse)
            assert sizes[0] == 1 and set([3, 5, 12, 24, 40]) <= set(sizes.tolist())
            assert np.all(np.diff(sizes) > 0) and np.all(sizes[1:] <= 2 * sizes[:-1])
            for i, n in enumerate(sizes):
                for r in range(shape[0]):
                    for c in range(shape[1]):
                        assert lev[i, r, c] == t[r:r + n, c:c + n].max()
