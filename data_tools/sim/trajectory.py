"""Collision-free robot trajectories through a world, sampled at the scan rate.

Steps:

1. ``free_space``: rasterize the world on a coarse planning grid (a
   ``GridSpec`` square over the world), take the Euclidean distance transform
   as a conservative clearance map, and keep the largest connected region where
   the robot fits that does not reach the grid border (the inside of the building;
   in a world with a route, the region the route runs through).
2. Goals: random cells of that region at least ``min_goal_distance_m`` away; in
   a world with a route (a building's corridor loop), most goals lie on the
   route a quarter to half of its length ahead, so the robot drives round the
   loop (sometimes turning back), with detours to random goals (into rooms).
3. ``plan_path``: A* on the 8-connected grid with a cost that grows near
   obstacles, so paths keep to the middle of rooms, doors and aisles; then the
   path is resampled and smoothed by a moving average where the smoothed path
   keeps its clearance.
4. ``_drive_leg``: a pure-pursuit controller drives the path with unicycle
   kinematics (exact arcs) under speed, yaw-rate and acceleration limits,
   turning on the spot when the path starts behind the robot and braking to a
   stop at the goal. At goals the robot may pause, turn, or spin fast.
5. Every leg is checked against the exact geometry: no pose may come closer
   to an obstacle than the robot radius; a leg that does is driven again with
   a shorter look-ahead and lower speed, or dropped.

Control runs at an integer multiple of the scan rate (>= 50 Hz); poses are
taken at the scan times. Also a simple wheel-odometry model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from data_tools.sim.config import TrajectoryConfig
from data_tools.sim.worlds import World
from gridodom import se2
from gridodom.errors import GridodomError
from gridodom.grid import GridSpec

__all__ = [
    "FreeSpace",
    "free_space",
    "cost_map",
    "plan_path",
    "distance_to_world",
    "drive_trajectory",
    "noisy_odometry",
]


@dataclass(frozen=True)
class FreeSpace:
    """Planning grid of a world: conservative clearance (m) per cell and the robot's region."""

    spec: GridSpec
    centre: tuple[float, float]
    clearance: np.ndarray  # (H, W) float32: distance from the cell centre to the nearest obstacle is >= this
    reachable: np.ndarray  # (H, W) bool: cells the robot (radius) can reach from each other

    @property
    def resolution_m(self) -> float:
        return self.spec.resolution_m

    def cells(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of points (..., 2), clipped into the grid."""
        r, c = self.spec.cell_index(xy, self.centre)
        n = self.spec.size_cells
        return np.clip(r, 0, n - 1), np.clip(c, 0, n - 1)

    def centres(self, rows, cols) -> np.ndarray:
        """(..., 2) metric centres of cells."""
        rc = np.stack([np.asarray(rows, float) + 0.5, np.asarray(cols, float) + 0.5], -1)
        return self.spec.cells_to_metres(rc, self.centre)

    def clearance_at(self, xy) -> np.ndarray:
        r, c = self.cells(xy)
        return self.clearance[r, c]


def _sample_segments(segs: np.ndarray, step: float) -> np.ndarray:
    pts = [np.zeros((0, 2))]
    for x0, y0, x1, y1 in segs:
        n = int(math.ceil(math.hypot(x1 - x0, y1 - y0) / step)) + 1
        t = np.linspace(0.0, 1.0, n)[:, None]
        pts.append(np.c_[x0 + t[:, 0] * (x1 - x0), y0 + t[:, 0] * (y1 - y0)])
    return np.concatenate(pts)


def free_space(world: World, resolution_m: float, radius_m: float, pad_m: float = 1.5,
               slack_m: float = 0.02) -> FreeSpace:
    """The planning grid of ``world`` for a robot of ``radius_m``; GridodomError if it fits nowhere."""
    x0, y0, x1, y1 = world.bounds
    span = max(x1 - x0, y1 - y0) + 2 * pad_m
    n = int(math.ceil(span / resolution_m))
    spec = GridSpec(size_cells=n, span_m=n * resolution_m, robot_radius_m=min(radius_m, n * resolution_m / 4))
    centre = ((x0 + x1) / 2, (y0 + y1) / 2)
    occ = np.zeros(spec.shape, bool)
    pts = [_sample_segments(world.segments, resolution_m / 3)]
    for cx, cy, r in world.circles:
        k = max(8, int(math.ceil(2 * math.pi * r / (resolution_m / 3))))
        a = np.linspace(0, 2 * math.pi, k, endpoint=False)
        pts.append(np.c_[cx + r * np.cos(a), cy + r * np.sin(a)])
        pts.append(np.array([[cx, cy]]))
    pts = np.concatenate(pts)
    r, c = spec.cell_index(pts, centre)
    inside = (r >= 0) & (r < n) & (c >= 0) & (c < n)
    occ[r[inside], c[inside]] = True
    for cx, cy, rad in world.circles:  # fill the discs (pillars are solid)
        rr, cc = spec.cell_index(np.array([[cx - rad, cy + rad], [cx + rad, cy - rad]]), centre)
        rs, cs = np.arange(max(rr[0], 0), min(rr[1], n - 1) + 1), np.arange(max(cc[0], 0), min(cc[1], n - 1) + 1)
        if len(rs) and len(cs):
            xy = spec.cells_to_metres(np.stack(np.meshgrid(rs + 0.5, cs + 0.5, indexing="ij"), -1), centre)
            occ[np.ix_(rs, cs)] |= np.hypot(xy[..., 0] - cx, xy[..., 1] - cy) <= rad
    # distance from a free cell centre to the nearest occupied cell centre, less half a
    # cell diagonal: a lower bound of the distance to the geometry
    dist = ndimage.distance_transform_edt(~occ) * resolution_m
    clearance = np.maximum(dist - 0.71 * resolution_m, 0.0).astype(np.float32)
    ok = clearance >= radius_m + slack_m
    labels, count = ndimage.label(ok, structure=np.ones((3, 3), bool))
    border = np.unique(np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]])
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    sizes[0] = 0
    sizes[border] = 0
    if count == 0 or sizes.max() == 0:
        raise GridodomError(f"{world.kind} world (seed {world.seed}): no enclosed free space for a robot "
                            f"of radius {radius_m} m")
    region = int(np.argmax(sizes))
    if world.route is not None:  # the region the route runs through (not, say, a closed courtyard)
        loop = np.r_[world.route, world.route[:1]]
        rr, cc = spec.cell_index(_sample_segments(np.c_[loop[:-1], loop[1:]], resolution_m), centre)
        on = labels[np.clip(rr, 0, n - 1), np.clip(cc, 0, n - 1)]
        on = on[sizes[on] > 0]
        if len(on):
            region = int(np.argmax(np.bincount(on)))
    return FreeSpace(spec, centre, clearance, labels == region)


def cost_map(fs: FreeSpace, preferred_clearance_m: float, weight: float = 3.0) -> np.ndarray:
    """Per-cell cost factor (>= 1; inf outside the region): dearer where clearance is short."""
    shortfall = np.clip((preferred_clearance_m - fs.clearance) / preferred_clearance_m, 0.0, 1.0)
    cost = 1.0 + weight * shortfall.astype(np.float64)
    cost[~fs.reachable] = np.inf
    return cost


# ---------------------------------------------------------------------------- A*


@numba.njit(cache=True)
def _heap_push(hk, hv, size, key, val):
    if size >= hk.shape[0]:
        nk = np.empty(hk.shape[0] * 2)
        nv = np.empty(hv.shape[0] * 2, np.int64)
        nk[:size] = hk[:size]
        nv[:size] = hv[:size]
        hk, hv = nk, nv
    i = size
    hk[i] = key
    hv[i] = val
    while i > 0:
        p = (i - 1) // 2
        if hk[p] <= hk[i]:
            break
        hk[p], hk[i] = hk[i], hk[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    return hk, hv, size + 1


@numba.njit(cache=True)
def _heap_pop(hk, hv, size):
    key, val = hk[0], hv[0]
    size -= 1
    hk[0], hv[0] = hk[size], hv[size]
    i = 0
    while True:
        a, b = 2 * i + 1, 2 * i + 2
        m = i
        if a < size and hk[a] < hk[m]:
            m = a
        if b < size and hk[b] < hk[m]:
            m = b
        if m == i:
            break
        hk[m], hk[i] = hk[i], hk[m]
        hv[m], hv[i] = hv[i], hv[m]
        i = m
    return key, val, size


@numba.njit(cache=True)
def _astar(cost, sr, sc, gr, gc):
    """Cells (K, 2) of the cheapest 8-connected path from (sr, sc) to (gr, gc); empty if none."""
    h, w = cost.shape
    g = np.full(h * w, np.inf)
    parent = np.full(h * w, -1, np.int64)
    closed = np.zeros(h * w, np.bool_)
    hk = np.empty(1024)
    hv = np.empty(1024, np.int64)
    size = 0
    s = sr * w + sc
    goal = gr * w + gc
    g[s] = 0.0
    hk, hv, size = _heap_push(hk, hv, size, 0.0, s)
    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    found = False
    while size > 0:
        _, u, size = _heap_pop(hk, hv, size)
        if closed[u]:
            continue
        if u == goal:
            found = True
            break
        closed[u] = True
        ur, uc = u // w, u % w
        for k in range(8):
            vr, vc = ur + dr[k], uc + dc[k]
            if vr < 0 or vr >= h or vc < 0 or vc >= w:
                continue
            cv = cost[vr, vc]
            if not np.isfinite(cv):
                continue
            if dr[k] != 0 and dc[k] != 0 and not (np.isfinite(cost[ur, vc]) and np.isfinite(cost[vr, uc])):
                continue  # no diagonal squeeze between two blocked cells
            step = 1.4142135623730951 if (dr[k] != 0 and dc[k] != 0) else 1.0
            v = vr * w + vc
            nd = g[u] + step * 0.5 * (cost[ur, uc] + cv)
            if nd < g[v]:
                g[v] = nd
                parent[v] = u
                ddr, ddc = abs(vr - gr), abs(vc - gc)
                hh = max(ddr, ddc) + 0.41421356 * min(ddr, ddc)  # octile distance: admissible
                hk, hv, size = _heap_push(hk, hv, size, nd + hh, v)
    if not found:
        return np.zeros((0, 2), np.int64)
    n = 0
    u = goal
    while u != -1:
        n += 1
        u = parent[u]
    out = np.empty((n, 2), np.int64)
    u = goal
    for i in range(n - 1, -1, -1):
        out[i, 0] = u // w
        out[i, 1] = u % w
        u = parent[u]
    return out


def _resample(path: np.ndarray, step: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    if s[-1] < 1e-9:
        return path[:1]
    n = max(2, int(math.ceil(s[-1] / step)) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.c_[np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])]


def plan_path(fs: FreeSpace, cost: np.ndarray, start_xy, goal_xy, min_clearance_m: float,
              smooth_m: float = 0.8) -> np.ndarray | None:
    """A smoothed collision-free path (K, 2) from ``start_xy`` to ``goal_xy``, or None."""
    (sr,), (sc,) = fs.cells(np.asarray([start_xy], float))
    (gr,), (gc,) = fs.cells(np.asarray([goal_xy], float))
    if not (np.isfinite(cost[sr, sc]) and np.isfinite(cost[gr, gc])):
        return None
    cells = _astar(cost, int(sr), int(sc), int(gr), int(gc))
    if len(cells) == 0:
        return None
    pts = fs.centres(cells[:, 0], cells[:, 1])
    pts[0], pts[-1] = start_xy, goal_xy
    pts = _resample(pts, fs.resolution_m)
    raw = pts.copy()
    win = max(1, int(round(smooth_m / fs.resolution_m / 2)))
    kernel = np.ones(2 * win + 1) / (2 * win + 1)
    for _ in range(3):
        padded = np.r_[np.repeat(pts[:1], win, 0), pts, np.repeat(pts[-1:], win, 0)]
        sm = np.c_[np.convolve(padded[:, 0], kernel, "valid"), np.convolve(padded[:, 1], kernel, "valid")]
        ok = fs.clearance_at(sm) >= min_clearance_m
        pts = np.where(ok[:, None], sm, raw)
        pts[0], pts[-1] = start_xy, goal_xy
    return _resample(pts, fs.resolution_m)


# ---------------------------------------------------------------------------- exact clearance


def distance_to_world(world: World, xy) -> np.ndarray:
    """(N,) exact distance of points (N, 2) to the nearest segment or circle surface (m)."""
    p = np.asarray(xy, np.float64).reshape(-1, 2)
    best = np.full(len(p), np.inf)
    for chunk in range(0, len(p), 2048):
        q = p[chunk:chunk + 2048]
        d = np.full(len(q), np.inf)
        if len(world.segments):
            a = world.segments[None, :, :2]
            e = world.segments[None, :, 2:] - a
            w = q[:, None, :] - a
            t = np.clip((w * e).sum(-1) / np.maximum((e * e).sum(-1), 1e-18), 0.0, 1.0)
            d = np.minimum(d, np.linalg.norm(w - t[..., None] * e, axis=-1).min(1))
        if len(world.circles):
            c = world.circles
            dc = np.abs(np.linalg.norm(q[:, None, :] - c[None, :, :2], axis=-1) - c[None, :, 2])
            d = np.minimum(d, dc.min(1))
        best[chunk:chunk + 2048] = d
    return best


# ---------------------------------------------------------------------------- driving


@numba.njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


@numba.njit(cache=True)
def _step(x, y, th, v, w, dt):
    """Exact unicycle motion for ``dt`` at constant (v, w)."""
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(th), y + v * dt * math.sin(th), th
    th2 = th + w * dt
    return x + v / w * (math.sin(th2) - math.sin(th)), y - v / w * (math.cos(th2) - math.cos(th)), th2


@numba.njit(cache=True)
def _drive_leg(path, x, y, th, speeds, speed_period, lookahead, w_max, a_max, alpha_max, dt, max_steps):
    """Pure pursuit along ``path`` (K, 2) from rest; returns (states (n, 3), reached).

    The cruise speed is ``speeds[k]`` during the k-th ``speed_period`` seconds of the leg.
    """
    k = path.shape[0]
    cum = np.zeros(k)
    for i in range(1, k):
        cum[i] = cum[i - 1] + math.hypot(path[i, 0] - path[i - 1, 0], path[i, 1] - path[i - 1, 1])
    total = cum[k - 1]
    out = np.empty((max_steps, 3))
    v = 0.0
    w = 0.0
    idx = 0
    reached = False
    n = 0
    for n in range(max_steps):
        v_cruise = speeds[min(int(n * dt / speed_period), speeds.shape[0] - 1)]
        # progress: the nearest path point, searched forward from the last one
        best = (path[idx, 0] - x) ** 2 + (path[idx, 1] - y) ** 2
        j = idx
        for m in range(idx + 1, min(idx + 40, k)):
            d = (path[m, 0] - x) ** 2 + (path[m, 1] - y) ** 2
            if d < best:
                best = d
                j = m
        idx = j
        gx, gy = path[k - 1, 0], path[k - 1, 1]
        d_goal = math.hypot(gx - x, gy - y)
        if d_goal < 0.05 and abs(v) < 0.03:
            reached = True
            break
        s_t = min(cum[idx] + lookahead, total)
        t = idx
        while t < k - 1 and cum[t + 1] < s_t:
            t += 1
        if t < k - 1 and cum[t + 1] > cum[t]:
            f = (s_t - cum[t]) / (cum[t + 1] - cum[t])
            tx = path[t, 0] + f * (path[t + 1, 0] - path[t, 0])
            ty = path[t, 1] + f * (path[t + 1, 1] - path[t, 1])
        else:
            tx, ty = gx, gy
        ld = max(math.hypot(tx - x, ty - y), 1e-3)
        alpha = _wrap(math.atan2(ty - y, tx - x) - th)
        remaining = total - cum[idx]
        if abs(alpha) > 1.0 and remaining > 0.3:  # the path is behind: turn on the spot
            v_des = 0.0
            w_des = math.copysign(min(w_max, math.sqrt(2 * alpha_max * 0.8 * abs(alpha))), alpha)
        else:
            kappa = 2.0 * math.sin(alpha) / ld
            v_des = v_cruise * max(math.cos(alpha), 0.2)
            if abs(kappa) > 1e-9:
                v_des = min(v_des, 0.9 * w_max / abs(kappa))
            v_des = min(v_des, math.sqrt(2 * a_max * 0.8 * max(min(d_goal, remaining + 0.05) - 0.02, 0.0)))
            w_des = v_des * kappa
        v += min(max(v_des - v, -a_max * dt), a_max * dt)
        w += min(max(w_des - w, -alpha_max * dt), alpha_max * dt)
        w = min(max(w, -w_max), w_max)
        x, y, th = _step(x, y, th, v, w, dt)
        out[n, 0] = x
        out[n, 1] = y
        out[n, 2] = th
    if reached:
        return out[:n], True
    return out[:max_steps], False


@numba.njit(cache=True)
def _rotate(x, y, th, angle, rate, alpha_max, dt):
    """Turn on the spot by ``angle`` (rad) at up to ``rate`` rad/s from rest; states (n, 3)."""
    n_max = int((abs(angle) / rate + 2 * rate / alpha_max) / dt) + 50
    out = np.empty((n_max, 3))
    turned = 0.0
    w = 0.0
    sgn = 1.0 if angle >= 0 else -1.0
    n = 0
    while n < n_max:
        rest = abs(angle) - turned
        if rest < 1e-3 and abs(w) < 1e-2:
            break
        w_des = sgn * min(rate, math.sqrt(2 * alpha_max * 0.9 * max(rest, 0.0)))
        w += min(max(w_des - w, -alpha_max * dt), alpha_max * dt)
        th += w * dt
        turned += sgn * w * dt
        out[n, 0] = x
        out[n, 1] = y
        out[n, 2] = th
        n += 1
    return out[:n]


class _Route:
    """A closed polyline (K, 2) measured by arc length."""

    def __init__(self, pts: np.ndarray):
        self.a = np.asarray(pts, np.float64)
        self.e = np.roll(self.a, -1, axis=0) - self.a
        self.lengths = np.linalg.norm(self.e, axis=1)
        self.start = np.r_[0.0, np.cumsum(self.lengths)[:-1]]
        self.length = float(self.lengths.sum())

    def locate(self, xy) -> float:
        """Arc length of the route point nearest to ``xy``."""
        w = np.asarray(xy, float) - self.a
        t = np.clip((w * self.e).sum(1) / np.maximum(self.lengths ** 2, 1e-18), 0.0, 1.0)
        d = np.linalg.norm(w - t[:, None] * self.e, axis=1)
        k = int(np.argmin(d))
        return float(self.start[k] + t[k] * self.lengths[k])

    def point(self, s: float) -> np.ndarray:
        s = s % self.length
        k = min(int(np.searchsorted(self.start, s, side="right")) - 1, len(self.a) - 1)
        return self.a[k] + (s - self.start[k]) / max(self.lengths[k], 1e-18) * self.e[k]


_ROUTE_TURN_BACK_PROB = 0.15  # a route goal reverses the sense of travel round the loop


def _pick_goal(fs: FreeSpace, cells: np.ndarray, here, min_dist: float, rng) -> np.ndarray:
    """A random region cell at least ``min_dist`` from ``here`` (the farthest of 20 draws if none)."""
    idx = rng.integers(0, len(cells), 20)
    xy = fs.centres(cells[idx, 0], cells[idx, 1])
    d = np.hypot(xy[:, 0] - here[0], xy[:, 1] - here[1])
    far = np.flatnonzero(d >= min_dist)
    return xy[far[0]] if len(far) else xy[int(np.argmax(d))]


def drive_trajectory(world: World, fs: FreeSpace, n_scans: int, rate_hz: float, cfg: TrajectoryConfig,
                     radius_m: float, rng) -> np.ndarray:
    """(n_scans, 3) robot poses at the scan times ``i / rate_hz``, clear of obstacles by ``radius_m``."""
    sub = max(1, int(math.ceil(50.0 / rate_hz)))
    dt = 1.0 / (rate_hz * sub)
    need = (n_scans - 1) * sub + 1
    w_max = math.radians(cfg.max_yaw_rate_dps)
    alpha_max = math.radians(cfg.max_yaw_accel_dps2)
    roomy = fs.reachable & (fs.clearance >= radius_m + cfg.clearance_margin_m)
    cells = np.argwhere(roomy if roomy.sum() >= 20 else fs.reachable)
    goal_cells = cells
    pref = radius_m + cfg.clearance_margin_m + 0.3
    cost = cost_map(fs, pref)
    start = fs.centres(*cells[int(rng.integers(len(cells)))])
    pose = np.array([start[0], start[1], rng.uniform(-math.pi, math.pi)])
    route = None if world.route is None else _Route(world.route)
    if route is not None:
        goal_xy = fs.centres(goal_cells[:, 0], goal_cells[:, 1])
        sense = 1.0 if rng.random() < 0.5 else -1.0
    chunks = [pose[None]]
    total = 1
    fails = 0
    while total < need:
        u = rng.random()
        act = None
        if u < cfg.spin_prob:
            ang = math.radians(rng.uniform(*cfg.spin_angle_deg)) * rng.choice([-1.0, 1.0])
            act = _rotate(pose[0], pose[1], pose[2], ang, math.radians(cfg.spin_rate_dps), alpha_max, dt)
        elif u < cfg.spin_prob + cfg.turn_prob:
            ang = math.radians(rng.uniform(45, 180)) * rng.choice([-1.0, 1.0])
            act = _rotate(pose[0], pose[1], pose[2], ang, w_max * rng.uniform(0.4, 0.8), alpha_max, dt)
        elif u < cfg.spin_prob + cfg.turn_prob + cfg.pause_prob:
            act = np.repeat(pose[None], int(rng.uniform(*cfg.pause_s) / dt), 0)
        if act is not None and len(act):
            chunks.append(act)
            total += len(act)
            pose = act[-1].copy()
            if total >= need:
                break
        if route is not None and rng.random() < cfg.route_goal_share:
            if rng.random() < _ROUTE_TURN_BACK_PROB:
                sense = -sense
            s = route.locate(pose[:2]) + sense * rng.uniform(*cfg.route_leg_share) * route.length
            target = route.point(s)
            goal = goal_xy[int(np.argmin(np.hypot(goal_xy[:, 0] - target[0], goal_xy[:, 1] - target[1])))]
        else:
            goal = _pick_goal(fs, goal_cells, pose, cfg.min_goal_distance_m, rng)
        path = plan_path(fs, cost, pose[:2], goal, radius_m + 0.05)
        leg = None
        if path is not None and len(path) >= 2:
            length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
            # the cruise speed changes every few seconds, so that each trajectory sees many speeds
            period = rng.uniform(2.0, 4.0)
            speeds = rng.uniform(cfg.min_speed_mps, cfg.max_speed_mps,
                                 int(length / (cfg.min_speed_mps * period)) + 2)
            for attempt in range(3):
                la, vc = cfg.lookahead_m * 0.6 ** attempt, np.maximum(speeds * 0.7 ** attempt, 0.1)
                max_steps = int((length / (0.5 * vc.min()) + 15.0) / dt)
                states, reached = _drive_leg(path, pose[0], pose[1], pose[2], vc, period, la, w_max,
                                             cfg.max_accel_mps2, alpha_max, dt, max_steps)
                if reached and len(states) and distance_to_world(world, states[:, :2]).min() >= radius_m:
                    leg = states
                    break
        if leg is None:
            fails += 1
            if fails > 40:
                raise GridodomError(f"{world.kind} world (seed {world.seed}): could not drive a "
                                    f"collision-free trajectory ({fails} goals failed)")
            continue
        fails = 0
        if len(leg):
            chunks.append(leg)
            total += len(leg)
            pose = leg[-1].copy()
    states = np.concatenate(chunks)[:need]
    poses = states[::sub][:n_scans].copy()
    poses[:, 2] = se2.wrap_angle(poses[:, 2])
    return poses


def noisy_odometry(poses: np.ndarray, cfg: TrajectoryConfig, rng) -> np.ndarray:
    """Wheel odometry: the reference steps with noise growing with distance and turn, chained."""
    steps = se2.relative_steps(poses)
    trans = np.linalg.norm(steps[:, :2], axis=1)
    rot = np.abs(steps[:, 2])
    noisy = steps.copy()
    noisy[:, :2] *= (1.0 + cfg.odom_trans_noise * rng.standard_normal(len(steps)))[:, None]
    noisy[:, 2] += (cfg.odom_rot_noise * rot + math.radians(cfg.odom_rot_per_m_deg) * trans) \
        * rng.standard_normal(len(steps))
    return se2.accumulate(poses[0], noisy)
