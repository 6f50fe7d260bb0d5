"""People walking through a world: moving circles, one position per scan.

Each person walks planned paths between random goals of the free space at
their own speed and pauses at goals. People yield to the robot: a person
within ``stop_m`` of the robot stands still, and one the robot comes too close
to steps aside (is pushed away from it, where there is room). Their circles
make consecutive scans disagree, as real people do.
"""

from __future__ import annotations

import math

import numpy as np

from data_tools.sim.trajectory import FreeSpace, cost_map, plan_path

__all__ = ["walk_people"]


def _path_point(path: np.ndarray, cum: np.ndarray, s: float) -> np.ndarray:
    return np.array([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])])


def walk_people(fs: FreeSpace, robot_xy: np.ndarray, rate_hz: float, count: int, radius_m: tuple,
                speed_mps: tuple, robot_radius_m: float, rng, stop_m: float = 1.0) -> np.ndarray:
    """(N, count, 3) circles (x, y, r) of ``count`` people at the N scan times of ``robot_xy`` (N, 2)."""
    n = len(robot_xy)
    out = np.zeros((n, count, 3))
    if count == 0:
        return out
    dt = 1.0 / rate_hz
    region = np.argwhere(fs.reachable)
    base_cost = cost_map(fs, 0.6)
    for k in range(count):
        r = rng.uniform(*radius_m)
        cost = base_cost.copy()
        cost[fs.clearance < r + 0.02] = np.inf  # people wider than the robot keep off the walls too
        v = rng.uniform(*speed_mps)
        # start away from the robot's start so the first scans are not blocked
        for _ in range(50):
            c = region[int(rng.integers(len(region)))]
            pos = fs.centres(c[0], c[1])
            if np.hypot(*(pos - robot_xy[0])) > 2.5 and fs.clearance[c[0], c[1]] >= r + 0.1:
                break
        path, cum, s, wait = None, None, 0.0, 0.0
        offset = np.zeros(2)
        for i in range(n):
            if path is None or s >= cum[-1]:
                if wait > 0:  # pausing at the goal
                    wait -= dt
                else:
                    c = region[int(rng.integers(len(region)))]
                    p = plan_path(fs, cost, pos, fs.centres(c[0], c[1]), r + 0.05, smooth_m=0.6)
                    if p is not None and len(p) >= 2:
                        path = p
                        cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
                        s = 0.0
                        wait = rng.uniform(0.0, 3.0)  # the pause at the end of this path
            near = np.hypot(*(pos - robot_xy[i]))
            if path is not None and s < cum[-1] and near > stop_m:
                s = min(s + v * dt, cum[-1])
            base = pos if path is None else _path_point(path, cum, s)
            offset *= 0.9  # having stepped aside, drift back onto the path
            p = base + offset
            d = p - robot_xy[i]
            dist = math.hypot(d[0], d[1])
            keep = r + robot_radius_m + 0.1
            if dist < keep:
                pushed = robot_xy[i] + (d / dist if dist > 1e-6 else np.array([1.0, 0.0])) * keep
                if fs.clearance_at(pushed[None])[0] >= r:
                    offset = pushed - base
                    p = pushed
            pos = base
            out[i, k] = (p[0], p[1], r)
    return out
