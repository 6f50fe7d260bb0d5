"""SE(2) properties and hand-computed cases."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gridodom import se2

coord = st.floats(-50, 50, allow_nan=False)
# angles concentrated near the wrap-around at +-pi, plus anything in between
angle = st.one_of(st.floats(-np.pi, np.pi), st.floats(np.pi - 1e-6, np.pi), st.floats(-np.pi, -np.pi + 1e-6))
pose = st.tuples(coord, coord, angle).map(np.array)


def assert_pose_close(a, b, tol=1e-9):
    a, b = np.asarray(a), np.asarray(b)
    np.testing.assert_allclose(a[..., :2], b[..., :2], atol=tol)
    # compare angles on the circle: +pi and -pi are the same heading
    np.testing.assert_allclose(np.abs(se2.wrap_angle(a[..., 2] - b[..., 2])), 0, atol=tol)


def test_wrap_angle_half_open_interval():
    x = np.array([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.5, 7.0, -1e-18])
    w = se2.wrap_angle(x)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(w[:4], -np.pi)
    np.testing.assert_allclose(w[5], 7.0 - 2 * np.pi)


def test_compose_by_hand():
    # a: at (1, 2) facing +y; b: 1 m forward, 0 left, turn 90 deg -> (1, 3) facing -x
    a = [1.0, 2.0, np.pi / 2]
    b = [1.0, 0.0, np.pi / 2]
    np.testing.assert_allclose(se2.compose(a, b), [1.0, 3.0, -np.pi], atol=1e-12)


def test_transform_points_by_hand():
    p = se2.transform_points([1.0, 0.0, np.pi / 2], [[1.0, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(p, [[1.0, 1.0], [-1.0, 0.0]], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(pose)
def test_inverse_is_identity(a):
    assert_pose_close(se2.compose(a, se2.inverse(a)), np.zeros(3))
    assert_pose_close(se2.compose(se2.inverse(a), a), np.zeros(3))


@settings(max_examples=200, deadline=None)
@given(pose, pose, pose)
def test_associativity(a, b, c):
    assert_pose_close(se2.compose(se2.compose(a, b), c), se2.compose(a, se2.compose(b, c)), 1e-8)


@settings(max_examples=200, deadline=None)
@given(pose, pose)
def test_relative_then_compose_round_trip(a, b):
    assert_pose_close(se2.compose(a, se2.relative(a, b)), b, 1e-8)


@settings(max_examples=100, deadline=None)
@given(pose, pose)
def test_matrix_round_trip_and_product(a, b):
    assert_pose_close(se2.from_matrix(se2.to_matrix(a)), a)
    assert_pose_close(se2.from_matrix(se2.to_matrix(a) @ se2.to_matrix(b)), se2.compose(a, b), 1e-8)


@settings(max_examples=50, deadline=None)
@given(st.lists(pose, min_size=2, max_size=30))
def test_accumulate_inverts_relative_steps(poses):
    poses = np.stack(poses)
    assert_pose_close(se2.accumulate(poses[0], se2.relative_steps(poses)), poses, 1e-7)


@settings(max_examples=100, deadline=None)
@given(pose, st.tuples(coord, coord).map(np.array))
def test_point_mapping_matches_matrix(a, p):
    h = se2.to_matrix(a) @ np.r_[p, 1.0]
    np.testing.assert_allclose(se2.transform_points(a, p[None])[0], h[:2], atol=1e-9)


def test_vectorised_broadcasting():
    a = np.random.default_rng(0).normal(size=(5, 3))
    out = se2.compose(a, np.array([1.0, 0.0, 0.0]))
    assert out.shape == (5, 3)
    assert se2.relative_steps(a).shape == (4, 3)


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        se2.compose(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="points"):
        se2.transform_points(np.zeros(3), np.zeros((4, 3)))
