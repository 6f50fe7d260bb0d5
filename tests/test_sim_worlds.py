"""Worlds, free space, planning and driving: deterministic, enclosed, collision-free, within limits."""

import math

import numpy as np
import pytest

from data_tools.sim.config import WORLD_KINDS, BuildingConfig, TrajectoryConfig, WorldConfig
from data_tools.sim.people import walk_people
from data_tools.sim.raycast import build_scene, cast, cast_with_glass
from data_tools.sim.trajectory import (
    _astar,
    _Route,
    cost_map,
    distance_to_world,
    drive_trajectory,
    free_space,
    noisy_odometry,
    plan_path,
)
from data_tools.sim.worlds import World, make_world
from gridodom import se2
from gridodom.errors import ConfigError, GridodomError


@pytest.mark.parametrize("kind", WORLD_KINDS)
def test_worlds_are_deterministic_and_enclosed(kind):
    cfg = WorldConfig()
    w1, w2, w3 = make_world(kind, cfg, 11), make_world(kind, cfg, 11), make_world(kind, cfg, 12)
    np.testing.assert_array_equal(w1.segments, w2.segments)
    np.testing.assert_array_equal(w1.circles, w2.circles)
    assert not np.array_equal(w1.segments, w3.segments)
    fs = free_space(w1, 0.1, 0.2)
    # the robot's region is inside the building: never at the grid border
    assert fs.reachable.sum() > 100
    assert not (fs.reachable[0].any() or fs.reachable[-1].any() or fs.reachable[:, 0].any())
    # every cell of it keeps the robot radius from the exact geometry
    cells = np.argwhere(fs.reachable)[::97]
    assert distance_to_world(w1, fs.centres(cells[:, 0], cells[:, 1])).min() >= 0.2


def test_corridor_is_featureless():
    w = make_world("corridor", WorldConfig(), 3)
    assert len(w.segments) == 4 and len(w.circles) == 0
    x0, y0, x1, y1 = w.bounds
    assert 40 <= x1 - x0 <= 60 and 1.8 <= y1 - y0 <= 2.4


def test_apartment_rooms_are_connected():
    # every room gets a door, so almost all free space of an apartment is one region
    for seed in range(4):
        w = make_world("apartment", WorldConfig(), seed)
        fs = free_space(w, 0.1, 0.2)
        inside = fs.clearance >= 0.22
        x0, y0, x1, y1 = w.bounds
        xy = fs.centres(*np.nonzero(inside))
        in_box = (xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1)
        assert fs.reachable.sum() / in_box.sum() > 0.85


def test_unknown_kind_and_no_room():
    with pytest.raises(ConfigError, match="unknown"):
        make_world("castle", WorldConfig(), 0)
    tiny = World("box", np.array([[0, 0, 0.3, 0], [0.3, 0, 0.3, 0.3], [0.3, 0.3, 0, 0.3], [0, 0.3, 0, 0]], float),
                 np.zeros((0, 3)), 0)
    with pytest.raises(GridodomError, match="no enclosed free space"):
        free_space(tiny, 0.05, 0.2)


def test_astar_hand_case():
    # a 5 x 5 grid with a wall in column 2 except at row 4: the path must go round it
    cost = np.ones((5, 5))
    cost[0:4, 2] = np.inf
    path = _astar(cost, 0, 0, 0, 4)
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (0, 4)
    assert (4, 2) in {tuple(p) for p in path}
    assert all(np.isfinite(cost[r, c]) for r, c in path)
    assert np.all(np.abs(np.diff(path, axis=0)).max(1) == 1)  # 8-connected steps
    cost[4, 2] = np.inf
    assert len(_astar(cost, 0, 0, 0, 4)) == 0  # no way through


def test_plan_path_keeps_clearance():
    w = make_world("office", WorldConfig(), 5)
    fs = free_space(w, 0.1, 0.2)
    cells = np.argwhere(fs.reachable)
    a, b = fs.centres(*cells[0]), fs.centres(*cells[-1])
    path = plan_path(fs, cost_map(fs, 0.75), a, b, 0.25)
    assert path is not None
    np.testing.assert_allclose(path[0], a)
    np.testing.assert_allclose(path[-1], b)
    assert distance_to_world(w, path).min() >= 0.2


@pytest.mark.parametrize("kind", ["apartment", "warehouse"])
def test_trajectory_is_collision_free_and_within_limits(kind):
    cfg = TrajectoryConfig()
    w = make_world(kind, WorldConfig(), 21)
    fs = free_space(w, 0.1, 0.2)
    poses = drive_trajectory(w, fs, 300, 10.0, cfg, 0.2, np.random.default_rng(0))
    assert poses.shape == (300, 3)
    assert distance_to_world(w, poses[:, :2]).min() >= 0.2
    steps = se2.relative_steps(poses)
    # limits at 10 Hz: 1 m/s -> 0.1 m per scan, 90 deg/s -> 9 deg per scan
    assert np.linalg.norm(steps[:, :2], axis=1).max() <= 0.1 + 1e-9
    assert np.degrees(np.abs(steps[:, 2])).max() <= 9.0 + 1e-6
    assert np.abs(steps[:, 1]).max() < 0.01  # a unicycle does not slide sideways
    assert np.linalg.norm(steps[:, :2], axis=1).sum() > 5.0  # it actually drives
    again = drive_trajectory(w, fs, 300, 10.0, cfg, 0.2, np.random.default_rng(0))
    np.testing.assert_array_equal(poses, again)


def test_spins_and_odometry():
    cfg = TrajectoryConfig(spin_prob=1.0, turn_prob=0.0, pause_prob=0.0, spin_angle_deg=(360.0, 360.0))
    w = make_world("hall", WorldConfig(), 2)
    fs = free_space(w, 0.1, 0.2)
    poses = drive_trajectory(w, fs, 200, 10.0, cfg, 0.2, np.random.default_rng(1))
    yaw = np.degrees(np.abs(se2.relative_steps(poses)[:, 2]))
    # a 360 deg spin at 86 deg/s: several scans at ~8.6 deg, none beyond the 90 deg/s limit
    assert (yaw > 8.0).sum() >= 20 and yaw.max() <= 9.0 + 1e-6
    odo = noisy_odometry(poses, cfg, np.random.default_rng(0))
    assert odo.shape == poses.shape
    np.testing.assert_array_equal(odo[0], poses[0])
    err = np.linalg.norm(odo[:, :2] - poses[:, :2], axis=1)
    assert 0 < err[-1] < 0.1 * max(1.0, np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1).sum())


def test_people_walk_and_yield():
    w = make_world("hall", WorldConfig(), 4)
    fs = free_space(w, 0.1, 0.2)
    robot = drive_trajectory(w, fs, 150, 10.0, TrajectoryConfig(), 0.2, np.random.default_rng(2))
    people = walk_people(fs, robot[:, :2], 10.0, 4, (0.2, 0.2), (1.0, 1.0), 0.2, np.random.default_rng(3))
    assert people.shape == (150, 4, 3) and np.all(people[:, :, 2] == 0.2)
    moved = np.linalg.norm(people[-1, :, :2] - people[0, :, :2], axis=1)
    assert moved.max() > 1.0
    speed = np.linalg.norm(np.diff(people[:, :, :2], axis=0), axis=2) * 10
    assert np.percentile(speed, 90) < 1.5  # walking pace (pushes aside can be quicker)
    gap = np.linalg.norm(people[:, :, :2] - robot[:, None, :2], axis=2)
    assert (gap < 0.2 + 0.2 - 0.05).mean() < 0.02  # they rarely overlap the robot
    assert math.isfinite(people.sum())


def test_buildings_are_corridor_loops():
    cfg = BuildingConfig()
    kinds_of_block = set()
    for seed in (0, 1, 2, 3, 12, 13):  # 12 and 13 have courtyards
        w = make_world("building", WorldConfig(), seed)
        again = make_world("building", WorldConfig(), seed)
        np.testing.assert_array_equal(w.segments, again.segments)
        np.testing.assert_array_equal(w.glass, again.glass)
        np.testing.assert_array_equal(w.circles, again.circles)
        route = _Route(w.route)
        assert cfg.perimeter_m[0] <= route.length <= cfg.perimeter_m[1]
        # the whole loop is drivable, and the robot's region is the loop's (not a courtyard)
        fs = free_space(w, 0.1, 0.2)
        arc = np.linspace(0, route.length, 160, endpoint=False)
        pts = np.array([route.point(s) for s in arc])
        assert fs.reachable[fs.cells(pts)].mean() > 0.95
        # corridor walls 1.5-3 m apart: the nearest walls either side of the centre line
        near = distance_to_world(w, pts)
        half = np.median(near)
        assert cfg.corridor_width_m[0] / 2 - 1e-9 <= half <= cfg.corridor_width_m[1] / 2 + 1e-9
        # clutter leaves clutter_clear_m free: across the corridor, some point has half of it to spare
        ahead = np.array([route.point(s + 0.01) for s in arc]) - pts
        normal = np.c_[-ahead[:, 1], ahead[:, 0]] / np.linalg.norm(ahead, axis=1)[:, None]
        across = pts[:, None] + np.linspace(-half, half, 21)[None, :, None] * normal[:, None]
        room = distance_to_world(w, across.reshape(-1, 2)).reshape(len(pts), -1).max(1)
        assert room.min() >= cfg.clutter_clear_m / 2 - 0.03
        # rooms off the corridor: much more free space than the corridor itself
        assert fs.reachable.sum() * 0.01 > 1.5 * route.length * cfg.corridor_width_m[0]
        assert len(w.circles) > 20  # clutter, furniture legs, mullions
        assert w.glass.any()  # room fronts, windows or a courtyard
        # a courtyard: looking out from the middle of the block, glass comes first every way
        middle = w.route.mean(0)
        ahead = np.linspace(-math.pi, math.pi, 16, endpoint=False)
        pane, _ = cast(build_scene(w.segments[w.glass]), np.r_[middle, 0.0], ahead, 200.0)
        solid, _ = cast(build_scene(w.segments[~w.glass], w.circles), np.r_[middle, 0.0], ahead, 200.0)
        kinds_of_block.add("courtyard" if (pane < solid).mean() > 0.5 else "rooms or core")
    assert not np.array_equal(make_world("building", WorldConfig(), 8).segments[:4],
                              make_world("building", WorldConfig(), 9).segments[:4])
    assert kinds_of_block == {"courtyard", "rooms or core"}


@pytest.mark.parametrize("seed", [2, 13])
def test_building_trajectory_runs_round_the_loop(seed):
    w = make_world("building", WorldConfig(), seed)
    fs = free_space(w, 0.1, 0.2)
    route = _Route(w.route)
    lengths = {}
    for name, cfg in (("default", TrajectoryConfig()),
                      ("universal", TrajectoryConfig(max_speed_mps=1.5, max_yaw_rate_dps=120.0))):
        poses = drive_trajectory(w, fs, 500, 10.0, cfg, 0.2, np.random.default_rng(seed))
        assert distance_to_world(w, poses[:, :2]).min() >= 0.2
        lengths[name] = float(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1).sum())
        # progress along the loop (arc length, either sense) is most of the path: it runs round the loop
        s = np.array([route.locate(p) for p in poses[:, :2]])
        ds = (np.diff(s) + route.length / 2) % route.length - route.length / 2
        assert np.abs(ds).sum() > 0.7 * lengths[name]
    # 50 s at cruise speeds drawn from U(0.2, 1.0) m/s average 30 m at most; U(0.2, 1.5): 42.5 m
    assert lengths["default"] > 22.0 and lengths["universal"] > 30.0
    assert lengths["universal"] > 1.2 * lengths["default"]


def test_glass_returns_only_near_its_normal():
    # a glass pane at x = 2 in front of a wall at x = 4, and a pane with nothing behind it at y = 3
    opaque = build_scene(np.array([[4.0, -10.0, 4.0, 10.0]]))
    glass = build_scene(np.array([[2.0, -10.0, 2.0, 10.0], [-10.0, 3.0, 1.9, 3.0]]))
    angles = np.radians([0.0, 3.0, 10.0, 30.0, 60.0, 100.0, 135.0])
    r, c = cast_with_glass(opaque, glass, np.zeros(3), angles, 30.0, return_within_deg=5.0)
    # head on and 3 deg off: the pane; 10 and 30 deg: through it to the wall
    np.testing.assert_allclose(r[:4], [2.0, 2.0 / math.cos(math.radians(3)), 4.0 / math.cos(math.radians(10)),
                                       4.0 / math.cos(math.radians(30))])
    assert c[0] == pytest.approx(1.0) and r[4] == pytest.approx(4.0 / math.cos(math.radians(60)))
    # through the other pane (met 10 deg and 45 deg off its normal): nothing behind it
    assert np.isinf(r[5]) and np.isinf(r[6])
    never, _ = cast_with_glass(opaque, glass, np.zeros(3), angles, 30.0, return_within_deg=0.0)
    np.testing.assert_allclose(never[:2], [4.0, 4.0 / math.cos(math.radians(3))])


def test_building_glass_gives_no_returns():
    w = make_world("building", WorldConfig(), 13)  # a courtyard behind glass
    assert w.glass.sum() > 30
    fs = free_space(w, 0.1, 0.2)
    poses = drive_trajectory(w, fs, 100, 10.0, TrajectoryConfig(), 0.2, np.random.default_rng(0))
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    opaque = build_scene(w.segments[~w.glass], w.circles)
    glass = build_scene(w.segments[w.glass])
    through, _ = cast_with_glass(opaque, glass, poses, angles, 30.0, return_within_deg=0.0)
    seen, _ = cast(opaque, poses, angles, 30.0)
    pane, _ = cast(glass, poses, angles, 30.0)
    assert (pane < seen).mean() > 0.05  # many beams cross glass first ...
    np.testing.assert_array_equal(through, seen)  # ... and see only what lies behind it
    # with specular returns, only beams that meet the pane nearly head on come back from it
    spec, cos = cast_with_glass(opaque, glass, poses, angles, 30.0, return_within_deg=5.0)
    back = spec != seen
    assert 0 < back.sum() < 0.1 * (pane < seen).sum()
    assert cos[back].min() >= math.cos(math.radians(5.0)) - 1e-6


def test_building_config_is_checked():
    with pytest.raises(ConfigError, match="world.building.*short side"):
        BuildingConfig(perimeter_m=(12.0, 20.0))
    with pytest.raises(ConfigError, match="world.building.open_door_prob"):
        BuildingConfig(open_door_prob=1.5)
    with pytest.raises(ConfigError, match="route_leg_share"):
        TrajectoryConfig(route_leg_share=(0.3, 0.6))
