"""Ray casting against hand-computed cases, and the polar sweep against brute force."""

import math

import numpy as np
import pytest

from data_tools.sim.raycast import build_scene, cast
from gridodom.errors import ValidationError

WALL = np.array([[3.0, -5.0, 3.0, 5.0]])  # a wall at x = 3 m


@pytest.mark.parametrize("brute", [False, True])
def test_wall_at_known_distance(brute):
    scene = build_scene(WALL)
    # straight on: 3 m, head on; at 45 deg: 3 / cos 45 = 3 sqrt 2, incidence 45 deg
    r, c = cast(scene, [0.0, 0.0, 0.0], [0.0, math.pi / 4, -math.pi / 4], 12.0, brute_force=brute)
    np.testing.assert_allclose(r, [3.0, 3 * math.sqrt(2), 3 * math.sqrt(2)], atol=1e-12)
    np.testing.assert_allclose(c, [1.0, math.cos(math.pi / 4), math.cos(math.pi / 4)], atol=1e-6)
    # the sensor pose turns the beams: facing +y at (1, 0), the beam at -90 deg points to +x: 2 m
    r, _ = cast(scene, [1.0, 0.0, math.pi / 2], [-math.pi / 2], 12.0, brute_force=brute)
    np.testing.assert_allclose(r, [2.0], atol=1e-12)


@pytest.mark.parametrize("brute", [False, True])
def test_circle(brute):
    scene = build_scene(None, [[5.0, 0.0, 1.0]])
    # head on: 5 - 1 = 4 m; a beam aimed at y = 0.6 on the circle's near side:
    # the ray at angle a meets x^2 - 10 x cos(a) ... solved by hand below
    a = math.atan2(0.6, 5.0 - 0.8)  # towards the circle point (4.2, 0.6): |(4.2, 0.6) - (5, 0)| = 1
    r, c = cast(scene, [0.0, 0.0, 0.0], [0.0, a, math.pi / 2], 12.0, brute_force=brute)
    assert r[0] == pytest.approx(4.0, abs=1e-12)
    assert c[0] == pytest.approx(1.0, abs=1e-6)
    # the point (4.2, 0.6) is the first intersection iff the ray is not tangent; its distance:
    assert r[1] == pytest.approx(math.hypot(4.2, 0.6), abs=1e-9)
    # normal at (4.2, 0.6) is (-0.8, 0.6); the beam direction is (4.2, 0.6)/|.|
    expected_cos = abs(-0.8 * 4.2 + 0.6 * 0.6) / math.hypot(4.2, 0.6)
    assert c[1] == pytest.approx(expected_cos, abs=1e-6)
    assert np.isinf(r[2])  # the beam to the left misses


def test_tangent_and_inside_circle():
    scene = build_scene(None, [[5.0, 0.0, 1.0]])
    # tangent ray: the circle touches y = 1; a beam along y = 1 from (0, 1) grazes it at (5, 1)
    r, c = cast(scene, [0.0, 1.0, 0.0], [0.0], 12.0)
    assert r[0] == pytest.approx(5.0, abs=1e-6)
    assert c[0] == pytest.approx(0.0, abs=1e-3)
    # a sensor inside a circle (a person on the robot) does not see it
    r, _ = cast(scene, [5.0, 0.0, 0.0], [0.0, 1.0], 12.0)
    assert np.all(np.isinf(r))


@pytest.mark.parametrize("brute", [False, True])
def test_corner(brute):
    # two walls meeting at (2, 2): the 45 deg beam hits the corner itself at 2 sqrt 2
    segs = np.array([[2.0, -3.0, 2.0, 2.0], [-3.0, 2.0, 2.0, 2.0]])
    scene = build_scene(segs)
    r, _ = cast(scene, [0.0, 0.0, 0.0], [math.pi / 4, 0.0, math.pi / 2, math.radians(30)], 12.0,
                brute_force=brute)
    np.testing.assert_allclose(r[:3], [2 * math.sqrt(2), 2.0, 2.0], atol=1e-12)
    # at 30 deg the beam meets x = 2 at y = 2 tan 30 = 1.155 < 2: on the vertical wall
    assert r[3] == pytest.approx(2.0 / math.cos(math.radians(30)), abs=1e-12)


@pytest.mark.parametrize("brute", [False, True])
def test_miss_and_max_range(brute):
    scene = build_scene(WALL, [[0.0, 8.0, 0.5]])
    # backwards: nothing; at 90 deg: the circle at 7.5 m, but the limit is 6 m
    r, c = cast(scene, [0.0, 0.0, 0.0], [math.pi, math.pi / 2, np.nan], 6.0, brute_force=brute)
    assert np.isinf(r[0]) and c[0] == 0
    assert np.isinf(r[1])
    assert np.isnan(r[2])  # no beam
    r, _ = cast(scene, [0.0, 0.0, 0.0], [math.pi / 2], 8.0, brute_force=brute)
    assert r[0] == pytest.approx(7.5)


def test_sensor_outside_grid_and_empty_scene():
    scene = build_scene(WALL)
    # from x = -20 (outside the index grid) the wall is 23 m away
    r, _ = cast(scene, [-20.0, 0.0, 0.0], [0.0, math.pi], 30.0)
    assert r[0] == pytest.approx(23.0) and np.isinf(r[1])
    r, _ = cast(build_scene(None, None), [0.0, 0.0, 0.0], [0.0, 1.0], 10.0)
    assert np.all(np.isinf(r))


def test_moving_circles_per_scan():
    scene = build_scene(WALL)
    moving = np.array([[[1.5, 0.0, 0.5]], [[10.0, 10.0, 0.5]]])  # scan 0: a person 1 m ahead
    r, _ = cast(scene, np.zeros((2, 3)), np.zeros((2, 1)), 12.0, moving=moving)
    np.testing.assert_allclose(r[:, 0], [1.0, 3.0])


def test_sweep_matches_brute_force_on_random_scenes():
    rng = np.random.default_rng(7)
    for _ in range(3):
        a = rng.uniform(-8, 8, (150, 2))
        segs = np.c_[a, a + rng.uniform(-3, 3, (150, 2))]
        segs[:10, 2] = segs[:10, 0]  # some axis-aligned ones
        segs[10:20, 3] = segs[10:20, 1]
        circ = np.c_[rng.uniform(-8, 8, (20, 2)), rng.uniform(0.05, 0.6, 20)]
        scene = build_scene(segs, circ)
        poses = np.c_[rng.uniform(-9, 9, (60, 2)), rng.uniform(-4, 4, 60)]
        ang = rng.uniform(-np.pi, np.pi, (60, 200))
        rg, cg = cast(scene, poses, ang, 10.0)
        rb, cb = cast(scene, poses, ang, 10.0, brute_force=True)
        np.testing.assert_array_equal(rg, rb)
        np.testing.assert_allclose(cg, cb, atol=1e-6)
        assert 0.2 < np.isfinite(rg).mean() < 1.0  # the test saw both hits and misses


def test_invalid_input_is_rejected():
    scene = build_scene(WALL)
    with pytest.raises(ValidationError, match="max_range_m"):
        cast(scene, [0, 0, 0], [0.0], -1.0)
    with pytest.raises(ValidationError, match="max_range_m"):
        cast(scene, [0, 0, 0], [0.0], 0.0)
    with pytest.raises(ValidationError, match="poses"):
        cast(scene, [[0, 0]], [0.0], 5.0)
    with pytest.raises(ValidationError, match="poses"):
        cast(scene, [np.nan, 0, 0], [0.0], 5.0)
    with pytest.raises(ValidationError, match="angles"):
        cast(scene, np.zeros((2, 3)), np.zeros((3, 4)), 5.0)
    with pytest.raises(ValidationError, match="segments"):
        build_scene(np.zeros((3, 3)))
    with pytest.raises(ValidationError, match="circle 0"):
        build_scene(None, [[0.0, 0.0, -1.0]])


def test_wall_behind_across_the_angle_wrap_and_any_angle_order():
    # a wall at x = -3: beams near +-pi, given in [0, 2 pi) and shuffled, with NaN padding
    scene = build_scene([[-3.0, -4.0, -3.0, 4.0]])
    deg = np.array([180.0, 170.0, 190.0, 10.0, 359.0, np.nan])
    r, c = cast(scene, [0.0, 0.0, 0.0], np.radians(deg), 12.0)
    np.testing.assert_allclose(r[:3], [3.0, 3 / math.cos(math.radians(10)), 3 / math.cos(math.radians(10))])
    assert np.isinf(r[3]) and np.isinf(r[4]) and np.isnan(r[5])
    rb, _ = cast(scene, [0.0, 0.0, 0.0], np.radians(deg), 12.0, brute_force=True)
    np.testing.assert_array_equal(r, rb)
    # the sensor turned by pi sees the same wall straight ahead
    r2, _ = cast(scene, [0.0, 0.0, math.pi], [0.0], 12.0)
    assert r2[0] == pytest.approx(3.0)
