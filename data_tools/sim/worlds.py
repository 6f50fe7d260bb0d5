"""Procedural 2D indoor worlds as line segments and circles.

Five kinds, each a function of its config section and a numpy Generator:

- ``apartment``: a rectangle split recursively into rooms (binary space
  partition); every inner wall gets a door (or a wide opening) placed between
  the walls that meet it, so every room is reachable; furniture against the
  walls (beds, sofas, cabinets), tables seen as four legs with chairs, round
  things (plants, bins).
- ``office``: a straight corridor with offices on both sides, each with a door
  (a few closed), desks, chairs and cabinets, and sometimes a lobby at the end.
- ``warehouse``: a large room with rows of shelves (solid or open racks seen as
  posts) separated by aisles, a lab zone with benches and tables, and pillars.
- ``hall``: an open hall with recesses in its walls, a grid of pillars and a few
  benches, planters and kiosks.
- ``corridor``: a long featureless corridor, the degenerate case of scan matching.
- ``building``: a corridor loop round an inner block (rooms, a solid core or a
  glass-walled courtyard), rooms outside the loop with doors onto it (most
  open), boxes, shelves, bins and chairs (seen as their legs) along the
  corridor walls, glass room fronts and facade windows; its ``route`` is the
  loop's centre line, which the trajectory planner drives round.

Walls are single segments (no thickness). Everything is axis-aligned in the
world frame except chairs; nothing here knows about the robot but the
passage widths its config keeps (checked against the robot in
``config.resolve``). Glass panes are segments flagged in ``World.glass``: they
block the robot but not (mostly) the beams (``raycast.cast_with_glass``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_tools.sim.config import (
    ApartmentConfig,
    BuildingConfig,
    CorridorConfig,
    HallConfig,
    OfficeConfig,
    WarehouseConfig,
    WorldConfig,
)
from gridodom.errors import ConfigError

__all__ = ["World", "make_world", "GENERATORS"]


@dataclass(frozen=True)
class World:
    """Static geometry of one world."""

    kind: str
    segments: np.ndarray  # (S, 4) float64 x0, y0, x1, y1 (m)
    circles: np.ndarray  # (C, 3) float64 cx, cy, r (m)
    seed: int  # the seed it was made from
    glass: np.ndarray | None = None  # (S,) bool: segments that are glass panes (None: no glass)
    route: np.ndarray | None = None  # (K, 2) closed loop to drive round (a corridor loop's centre line) or None

    def __post_init__(self):
        glass = np.zeros(len(self.segments), bool) if self.glass is None else np.asarray(self.glass, bool)
        if glass.shape != (len(self.segments),):
            raise ConfigError(f"World.glass: expected shape ({len(self.segments)},), got {glass.shape}")
        object.__setattr__(self, "glass", glass)
        if self.route is not None:
            route = np.asarray(self.route, np.float64)
            if route.ndim != 2 or route.shape[1] != 2 or len(route) < 3:
                raise ConfigError(f"World.route: expected a closed loop of (K >= 3, 2) points, got {route.shape}")
            object.__setattr__(self, "route", route)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of all geometry (m)."""
        pts = [self.segments.reshape(-1, 2)]
        if len(self.circles):
            pts += [self.circles[:, :2] - self.circles[:, 2:], self.circles[:, :2] + self.circles[:, 2:]]
        p = np.concatenate(pts)
        lo, hi = p.min(0), p.max(0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _u(rng, lo_hi) -> float:
    lo, hi = lo_hi
    if hi <= lo:  # an empty range (rounding of a computed bound): its only value
        return float(lo)
    return float(rng.uniform(lo, hi))


# ---------------------------------------------------------------------------- geometry helpers


class _Builder:
    """Collects segments and circles; remembers footprints to keep items apart."""

    def __init__(self):
        self.segs: list[tuple[float, float, float, float]] = []
        self.circles: list[tuple[float, float, float]] = []
        self.boxes: list[tuple[float, float, float, float]] = []  # occupied AABBs
        self.keep_clear: list[tuple[float, float, float, float]] = []  # door zones etc.
        self.glass_segs: list[tuple[float, float, float, float]] = []
        self.route: list[tuple[float, float]] | None = None

    def seg(self, x0, y0, x1, y1):
        if np.hypot(x1 - x0, y1 - y0) > 1e-6:
            self.segs.append((float(x0), float(y0), float(x1), float(y1)))

    def glass_seg(self, x0, y0, x1, y1):
        if np.hypot(x1 - x0, y1 - y0) > 1e-6:
            self.glass_segs.append((float(x0), float(y0), float(x1), float(y1)))

    def polyline(self, pts, closed=True):
        n = len(pts)
        for i in range(n if closed else n - 1):
            a, b = pts[i], pts[(i + 1) % n]
            self.seg(a[0], a[1], b[0], b[1])

    def box(self, cx, cy, w, h, angle=0.0):
        c, s = np.cos(angle), np.sin(angle)
        corners = [(cx + c * dx - s * dy, cy + s * dx + c * dy)
                   for dx, dy in ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))]
        self.polyline(corners)

    def circle(self, cx, cy, r):
        self.circles.append((float(cx), float(cy), float(r)))

    def free(self, aabb, margin=0.0) -> bool:
        x0, y0, x1, y1 = aabb[0] - margin, aabb[1] - margin, aabb[2] + margin, aabb[3] + margin
        for bx0, by0, bx1, by1 in self.boxes + self.keep_clear:
            if x0 < bx1 and bx0 < x1 and y0 < by1 and by0 < y1:
                return False
        return True

    def world(self, kind: str, seed: int) -> World:
        segs = np.array(self.segs + self.glass_segs, np.float64).reshape(-1, 4)
        circ = np.array(self.circles, np.float64).reshape(-1, 3)
        glass = np.arange(len(segs)) >= len(self.segs)
        route = None if self.route is None else np.array(self.route, np.float64)
        return World(kind, segs, circ, seed, glass, route)


def _recessed_side(p, q, rng, n_max, width=(0.8, 2.0), depth=(0.15, 0.5)):
    """Points from ``p`` towards ``q`` (q excluded) with up to ``n_max`` recesses to the right.

    For a counter-clockwise outline the right of p->q is outside, so the recesses
    are niches in the wall (door recesses, windows bays).
    """
    p, q = np.asarray(p, float), np.asarray(q, float)
    length = float(np.linalg.norm(q - p))
    d = (q - p) / length
    out = np.array([d[1], -d[0]])
    pts = [p]
    s = 0.8
    for _ in range(int(rng.integers(0, n_max + 1))):
        w = _u(rng, width)
        start = s + _u(rng, (0.5, 4.0))
        if start + w > length - 0.8:
            break
        dep = _u(rng, depth)
        a, b = p + d * start, p + d * (start + w)
        pts += [a, a + out * dep, b + out * dep, b]
        s = start + w
    return pts


def _outline(b: _Builder, x0, y0, x1, y1, rng, n_recess=0):
    """A rectangular outer wall (counter-clockwise), optionally with recesses."""
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    pts = []
    for i in range(4):
        pts += _recessed_side(corners[i], corners[(i + 1) % 4], rng, n_recess)
    b.polyline(pts)


def _door_zone(x, y, along_x: bool, width: float):
    """A keep-clear box in front of and behind a door centred at (x, y)."""
    a, c = width / 2 + 0.4, 0.9
    return (x - a, y - c, x + a, y + c) if along_x else (x - c, y - a, x + c, y + a)


# ---------------------------------------------------------------------------- furniture


def _wall_box(b, room, rng, length=(0.5, 2.0), depth=(0.35, 0.9)) -> bool:
    """A box (bed, sofa, cabinet, desk) standing against a random wall of ``room``."""
    x0, y0, x1, y1 = room
    side = int(rng.integers(4))
    wall_len = (x1 - x0) if side in (0, 2) else (y1 - y0)
    ln = min(_u(rng, length), wall_len - 0.3)
    dp = min(_u(rng, depth), 0.35 * ((y1 - y0) if side in (0, 2) else (x1 - x0)))
    if ln < 0.3 or dp < 0.2:
        return False
    gap = _u(rng, (0.01, 0.08))
    t = _u(rng, (0.1, wall_len - ln - 0.1)) if wall_len - ln > 0.2 else 0.1
    if side == 0:  # bottom wall
        aabb = (x0 + t, y0 + gap, x0 + t + ln, y0 + gap + dp)
    elif side == 2:  # top wall
        aabb = (x0 + t, y1 - gap - dp, x0 + t + ln, y1 - gap)
    elif side == 1:  # right wall
        aabb = (x1 - gap - dp, y0 + t, x1 - gap, y0 + t + ln)
    else:
        aabb = (x0 + gap, y0 + t, x0 + gap + dp, y0 + t + ln)
    if not b.free(aabb, 0.1):
        return False
    b.boxes.append(aabb)
    b.box((aabb[0] + aabb[2]) / 2, (aabb[1] + aabb[3]) / 2, aabb[2] - aabb[0], aabb[3] - aabb[1])
    return True


def _table(b, room, rng, chairs=True) -> bool:
    """A table seen as four legs, with chairs (small boxes) along its long sides."""
    x0, y0, x1, y1 = room
    w, d = _u(rng, (0.7, 1.6)), _u(rng, (0.6, 1.0))
    if rng.random() < 0.5:
        w, d = d, w
    m = 0.7  # room to walk around it
    if x1 - x0 < w + 2 * m or y1 - y0 < d + 2 * m:
        return False
    cx, cy = _u(rng, (x0 + m + w / 2, x1 - m - w / 2)), _u(rng, (y0 + m + d / 2, y1 - m - d / 2))
    aabb = (cx - w / 2 - 0.35, cy - d / 2 - 0.35, cx + w / 2 + 0.35, cy + d / 2 + 0.35)
    if not b.free(aabb, 0.1):
        return False
    b.boxes.append(aabb)
    r = _u(rng, (0.02, 0.035))
    for sx in (-1, 1):
        for sy in (-1, 1):
            b.circle(cx + sx * (w / 2 - 0.05), cy + sy * (d / 2 - 0.05), r)
    if chairs:
        long_x = w >= d
        for k in range(int(rng.integers(0, 5))):
            side = 1 if k % 2 else -1
            off = _u(rng, (-0.25, 0.25)) * (w if long_x else d)
            ang = _u(rng, (-0.3, 0.3))
            if long_x:
                b.box(cx + off, cy + side * (d / 2 + 0.15), 0.4, 0.4, ang)
            else:
                b.box(cx + side * (w / 2 + 0.15), cy + off, 0.4, 0.4, ang)
    return True


def _round(b, room, rng, radius=(0.12, 0.35)) -> bool:
    """A round object (plant, bin, round table base), preferably near a corner."""
    x0, y0, x1, y1 = room
    r = _u(rng, radius)
    if rng.random() < 0.6:
        cx = (x0 + r + 0.05) if rng.random() < 0.5 else (x1 - r - 0.05)
        cy = (y0 + r + 0.05) if rng.random() < 0.5 else (y1 - r - 0.05)
    else:
        if x1 - x0 < 2 * r + 1.6 or y1 - y0 < 2 * r + 1.6:
            return False
        cx, cy = _u(rng, (x0 + r + 0.8, x1 - r - 0.8)), _u(rng, (y0 + r + 0.8, y1 - r - 0.8))
    aabb = (cx - r, cy - r, cx + r, cy + r)
    if not b.free(aabb, 0.1):
        return False
    b.boxes.append(aabb)
    b.circle(cx, cy, r)
    return True


def _desk(b, room, rng) -> bool:
    """An office desk against a wall with a chair (a circle) in front of it."""
    n = len(b.boxes)
    if not _wall_box(b, room, rng, length=(1.2, 1.8), depth=(0.6, 0.8)):
        return False
    x0, y0, x1, y1 = b.boxes[n]
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    rx0, ry0, rx1, ry1 = room
    # the chair stands on the room side of the desk
    dists = {"b": y0 - ry0, "t": ry1 - y1, "l": x0 - rx0, "r": rx1 - x1}
    side = max(dists, key=dists.get)
    rc = _u(rng, (0.22, 0.28))
    off = rc + _u(rng, (0.05, 0.25))
    pos = {"b": (cx, y0 - off), "t": (cx, y1 + off), "l": (x0 - off, cy), "r": (x1 + off, cy)}[side]
    b.circle(pos[0], pos[1], rc)
    return True


def _furnish(b, room, rng, count, kinds, weights):
    """Up to ``count`` items of the given kinds into ``room`` (x0, y0, x1, y1)."""
    inner = (room[0] + 0.02, room[1] + 0.02, room[2] - 0.02, room[3] - 0.02)
    placed, tries = 0, 0
    p = np.asarray(weights, float) / np.sum(weights)
    while placed < count and tries < 12 * max(count, 1):
        tries += 1
        if kinds[int(rng.choice(len(kinds), p=p))](b, inner, rng):
            placed += 1


_HOME = (_wall_box, _table, _round)
_HOME_W = (0.55, 0.25, 0.2)


# ---------------------------------------------------------------------------- apartment


def _bsp(rect, min_room, rng, walls, leaves, depth=0):
    x0, y0, x1, y1 = rect
    w, h = x1 - x0, y1 - y0
    can_v, can_h = w >= 2 * min_room, h >= 2 * min_room
    area = w * h
    stop = (not (can_v or can_h)) or (depth >= 2 and area < 22 and rng.random() < 0.6) or \
        (depth >= 3 and rng.random() < 0.35)
    if stop:
        leaves.append(rect)
        return
    vertical = can_v and (not can_h or (w > h if rng.random() < 0.8 else rng.random() < 0.5))
    if vertical:
        c = _u(rng, (x0 + min_room, x1 - min_room))
        walls.append(("v", c, y0, y1))
        _bsp((x0, y0, c, y1), min_room, rng, walls, leaves, depth + 1)
        _bsp((c, y0, x1, y1), min_room, rng, walls, leaves, depth + 1)
    else:
        c = _u(rng, (y0 + min_room, y1 - min_room))
        walls.append(("h", c, x0, x1))
        _bsp((x0, y0, x1, c), min_room, rng, walls, leaves, depth + 1)
        _bsp((x0, c, x1, y1), min_room, rng, walls, leaves, depth + 1)


def apartment(cfg: ApartmentConfig, rng) -> _Builder:
    b = _Builder()
    W = _u(rng, cfg.size_m)
    H = W * _u(rng, (0.6, 0.95))
    _outline(b, 0.0, 0.0, W, H, rng, n_recess=1)
    walls, leaves = [], []
    _bsp((0.0, 0.0, W, H), cfg.room_min_m, rng, walls, leaves)
    frame = 0.15  # door frame: no door closer than this to a meeting wall
    for axis, c, a, e in walls:
        # where other walls end on this one: doors must fall between them
        stops = [a, e]
        for ax2, c2, a2, e2 in walls:
            if ax2 != axis and a < c2 < e and (abs(a2 - c) < 1e-9 or abs(e2 - c) < 1e-9):
                stops.append(c2)
        stops = sorted(stops)
        dw = _u(rng, cfg.door_width_m)
        gaps = [(lo, hi) for lo, hi in zip(stops[:-1], stops[1:]) if hi - lo >= dw + 2 * frame]
        if not gaps:  # rooms too small for this door: the widest stretch gets a narrower one
            lo, hi = max(zip(stops[:-1], stops[1:]), key=lambda g: g[1] - g[0])
            dw = hi - lo - 2 * frame
            if dw < 0.5:
                b.seg(*((c, a, c, e) if axis == "v" else (a, c, e, c)))
                continue
            gaps = [(lo, hi)]
        lo, hi = gaps[int(rng.integers(len(gaps)))]
        if rng.random() < 0.15 and hi - lo > dw + 1.0:  # an open-plan passage instead of a door
            dw = min(hi - lo - 2 * frame, _u(rng, (1.6, 3.0)))
        d0 = _u(rng, (lo + frame, hi - frame - dw))
        d1 = d0 + dw
        if axis == "v":
            b.seg(c, a, c, d0)
            b.seg(c, d1, c, e)
            b.keep_clear.append(_door_zone(c, (d0 + d1) / 2, False, dw))
        else:
            b.seg(a, c, d0, c)
            b.seg(d1, c, e, c)
            b.keep_clear.append(_door_zone((d0 + d1) / 2, c, True, dw))
    for room in leaves:
        n = int(rng.integers(cfg.furniture_per_room[0], cfg.furniture_per_room[1] + 1))
        _furnish(b, room, rng, n, _HOME, _HOME_W)
    return b


# ---------------------------------------------------------------------------- office


def _partition(length, width_range, rng):
    """Cut [0, length] into pieces of widths in ``width_range`` (the last one absorbs the rest)."""
    cuts = [0.0]
    while length - cuts[-1] > 2 * width_range[0]:
        w = _u(rng, width_range)
        if length - (cuts[-1] + w) < width_range[0]:
            break
        cuts.append(cuts[-1] + w)
    cuts.append(length)
    return cuts


def office(cfg: OfficeConfig, rng) -> _Builder:
    b = _Builder()
    L = _u(rng, cfg.length_m)
    cw = _u(rng, cfg.corridor_width_m)
    ds, dn = _u(rng, cfg.room_depth_m), _u(rng, cfg.room_depth_m)
    lobby = _u(rng, (4.0, 7.0)) if rng.random() < 0.5 else 0.0
    _outline(b, 0.0, -ds, L + lobby, cw + dn, rng, n_recess=0)
    rooms = []
    for y_wall, y_far in ((0.0, -ds), (cw, cw + dn)):
        cuts = _partition(L, cfg.room_width_m, rng)
        doors = []
        for x0, x1 in zip(cuts[:-1], cuts[1:]):
            room = (x0, min(y_wall, y_far), x1, max(y_wall, y_far))
            rooms.append(room)
            dw = min(_u(rng, cfg.door_width_m), x1 - x0 - 0.8)
            d0 = _u(rng, (x0 + 0.3, x1 - 0.3 - dw))
            closed = rng.random() < 0.15
            if not closed:
                doors.append((d0, d0 + dw))
                b.keep_clear.append(_door_zone(d0 + dw / 2, y_wall, True, dw))
        for x in cuts[1:-1] + ([L] if lobby else []):
            b.seg(x, y_wall, x, y_far)
        x = 0.0
        for d0, d1 in doors:
            b.seg(x, y_wall, d0, y_wall)
            x = d1
        b.seg(x, y_wall, L, y_wall)
    # the corridor itself stays clear except for a few small things against its walls
    b.boxes.append((0.0, 0.0, L, cw))
    for room in rooms:
        n = int(rng.integers(1, 5))
        _furnish(b, room, rng, n, (_desk, _wall_box, _round, _table), (0.45, 0.25, 0.15, 0.15))
    b.boxes.pop(b.boxes.index((0.0, 0.0, L, cw)))
    for _ in range(int(rng.integers(0, 5))):
        r = _u(rng, (0.15, 0.28))
        cx = _u(rng, (1.0, L - 1.0))
        cy = r + 0.03 if rng.random() < 0.5 else cw - r - 0.03
        if b.free((cx - r, cy - r, cx + r, cy + r), 0.3):
            b.boxes.append((cx - r, cy - r, cx + r, cy + r))
            b.circle(cx, cy, r)
    if lobby:
        _furnish(b, (L, -ds, L + lobby, cw + dn), rng, int(rng.integers(2, 5)), _HOME, _HOME_W)
    return b


# ---------------------------------------------------------------------------- warehouse


def _shelf(b, x0, y0, x1, y1, rng):
    """A shelf unit: a solid box, or an open rack seen only as its posts."""
    b.boxes.append((x0, y0, x1, y1))
    if rng.random() < 0.7:
        b.box((x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0)
        return
    r = _u(rng, (0.035, 0.06))
    n = max(1, int(round((x1 - x0) / _u(rng, (1.2, 2.5)))))
    for x in np.linspace(x0 + r, x1 - r, n + 1):
        b.circle(x, y0 + r, r)
        b.circle(x, y1 - r, r)


def warehouse(cfg: WarehouseConfig, rng) -> _Builder:
    b = _Builder()
    W = _u(rng, cfg.size_m)
    H = W * _u(rng, (0.6, 0.9))
    _outline(b, 0.0, 0.0, W, H, rng, n_recess=2)
    m0 = _u(rng, (2.0, 3.0))  # aisle along the outer walls
    lab = rng.random() < 0.6
    x_split = W * _u(rng, (0.55, 0.75)) if lab else W - m0
    y = m0
    while True:
        depth = _u(rng, cfg.shelf_depth_m) * (2 if rng.random() < 0.5 else 1)
        if y + depth > H - m0:
            break
        x = m0
        while True:
            ln = _u(rng, cfg.shelf_length_m)
            if x + ln > x_split:
                ln = x_split - x
                if ln < 1.5:
                    break
            _shelf(b, x, y, x + ln, y + depth, rng)
            x += ln + _u(rng, cfg.aisle_width_m)
            if x >= x_split - 1.5:
                break
        y += depth + _u(rng, cfg.aisle_width_m)
    if lab:
        zone = (x_split + _u(rng, cfg.aisle_width_m), m0, W - m0, H - m0)
        y = zone[1]
        while y + 0.9 < zone[3]:
            x = zone[0]
            d = _u(rng, (0.7, 0.9))
            while x + 1.5 < zone[2]:
                ln = min(_u(rng, (1.5, 3.0)), zone[2] - x)
                if rng.random() < 0.5:
                    b.boxes.append((x, y, x + ln, y + d))
                    b.box(x + ln / 2, y + d / 2, ln, d)
                else:  # a table on legs
                    b.boxes.append((x, y, x + ln, y + d))
                    r = _u(rng, (0.02, 0.035))
                    for lx in (x + 0.05, x + ln - 0.05):
                        for ly in (y + 0.05, y + d - 0.05):
                            b.circle(lx, ly, r)
                x += ln + _u(rng, cfg.aisle_width_m)
            y += d + _u(rng, cfg.aisle_width_m)
    # structural pillars where they leave the aisles passable
    sp = _u(rng, (6.0, 9.0))
    half = _u(rng, (0.15, 0.25))
    for px in np.arange(sp, W - 1.0, sp):
        for py in np.arange(sp, H - 1.0, sp):
            aabb = (px - half, py - half, px + half, py + half)
            if b.free(aabb, 0.9):
                b.boxes.append(aabb)
                b.box(px, py, 2 * half, 2 * half)
    return b


# ---------------------------------------------------------------------------- hall


def hall(cfg: HallConfig, rng) -> _Builder:
    b = _Builder()
    W = _u(rng, cfg.size_m)
    H = W * _u(rng, (0.6, 0.9))
    _outline(b, 0.0, 0.0, W, H, rng, n_recess=3)
    sx, sy = _u(rng, cfg.pillar_spacing_m), _u(rng, cfg.pillar_spacing_m)
    r = _u(rng, cfg.pillar_radius_m)
    square = rng.random() < 0.4
    nx, ny = max(1, int((W - 2.0) // sx)), max(1, int((H - 2.0) // sy))
    ox, oy = (W - (nx - 1) * sx) / 2, (H - (ny - 1) * sy) / 2
    for i in range(nx):
        for j in range(ny):
            px, py = ox + i * sx, oy + j * sy
            b.boxes.append((px - r, py - r, px + r, py + r))
            if square:
                b.box(px, py, 2 * r, 2 * r)
            else:
                b.circle(px, py, r)
    placed = 0
    for _ in range(60):
        if placed >= int(rng.integers(3, 9)):
            break
        kind = rng.choice(3)
        cx, cy = _u(rng, (1.5, W - 1.5)), _u(rng, (1.5, H - 1.5))
        if kind == 0:  # bench
            w, h = _u(rng, (1.5, 2.5)), _u(rng, (0.4, 0.6))
            if rng.random() < 0.5:
                w, h = h, w
        elif kind == 1:  # planter
            w = h = 2 * _u(rng, (0.3, 0.6))
        else:  # kiosk / counter
            w, h = _u(rng, (1.0, 2.5)), _u(rng, (1.0, 2.0))
        aabb = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        if aabb[0] < 1.2 or aabb[1] < 1.2 or aabb[2] > W - 1.2 or aabb[3] > H - 1.2 or not b.free(aabb, 1.0):
            continue
        b.boxes.append(aabb)
        if kind == 1:
            b.circle(cx, cy, w / 2)
        else:
            b.box(cx, cy, w, h)
        placed += 1
    return b


# ---------------------------------------------------------------------------- corridor


def corridor(cfg: CorridorConfig, rng) -> _Builder:
    b = _Builder()
    L, w = _u(rng, cfg.length_m), _u(rng, cfg.width_m)
    b.polyline([(0.0, 0.0), (L, 0.0), (L, w), (0.0, w)])
    return b


# ---------------------------------------------------------------------------- building


class _Frame:
    """Axes of a straight corridor wall: ``u`` along it from ``p0``, ``v`` away from the corridor.

    The corridor lies at ``v`` in [-width, 0], rooms behind the wall at ``v > 0``.
    Frames are axis-aligned, so local boxes are world boxes.
    """

    def __init__(self, p0, d, n, length: float):
        self.p0, self.d, self.n = np.asarray(p0, float), np.asarray(d, float), np.asarray(n, float)
        self.length = length

    def pt(self, u, v) -> tuple[float, float]:
        p = self.p0 + u * self.d + v * self.n
        return float(p[0]), float(p[1])

    def aabb(self, u0, v0, u1, v1) -> tuple[float, float, float, float]:
        (xa, ya), (xb, yb) = self.pt(u0, v0), self.pt(u1, v1)
        return min(xa, xb), min(ya, yb), max(xa, xb), max(ya, yb)

    def seg(self, b: _Builder, u0, v0, u1, v1, glass=False):
        (xa, ya), (xb, yb) = self.pt(u0, v0), self.pt(u1, v1)
        (b.glass_seg if glass else b.seg)(xa, ya, xb, yb)

    def along_x(self) -> bool:
        return abs(self.d[0]) > 0.5


def _glass_run(b: _Builder, f: _Frame, u0: float, u1: float, rng):
    """Glass panes along the wall from ``u0`` to ``u1``, with a thin mullion between panes."""
    cuts = _partition(u1 - u0, (0.9, 1.6), rng) if u1 - u0 > 1.8 else [0.0, u1 - u0]
    for a, e in zip(cuts[:-1], cuts[1:]):
        f.seg(b, u0 + a, 0.0, u0 + e, 0.0, glass=True)
    for a in cuts[1:-1]:
        b.circle(*f.pt(u0 + a, 0.0), 0.03)


def _wall(b: _Builder, f: _Frame, u0: float, u1: float, openings, rng):
    """The wall at ``v = 0`` from ``u0`` to ``u1``: solid but for ``openings`` (a, e, "door" | "glass")."""
    u = u0
    for a, e, what in sorted(openings):
        f.seg(b, u, 0.0, a, 0.0)
        if what == "glass":
            _glass_run(b, f, a, e, rng)
        u = e
    f.seg(b, u, 0.0, u1, 0.0)


def _room_front(b: _Builder, f: _Frame, u0: float, u1: float, cfg: BuildingConfig, rng) -> list:
    """The openings of one room's wall onto the corridor: its door (if open), a glass front."""
    out = []
    dw = min(_u(rng, cfg.door_width_m), u1 - u0 - 0.8)
    d0 = _u(rng, (u0 + 0.3, u1 - 0.3 - dw))
    if rng.random() < cfg.open_door_prob:
        out.append((d0, d0 + dw, "door"))
        b.keep_clear.append(_door_zone(*f.pt(d0 + dw / 2, 0.0), f.along_x(), dw))
    if rng.random() < cfg.glass_front_prob:  # solid frames at the ends and round the door
        for a, e in ((u0 + 0.15, d0 - 0.1), (d0 + dw + 0.1, u1 - 0.15)):
            if e - a >= 0.6:
                out.append((a, e, "glass"))
    return out


def _rooms_behind(b: _Builder, f: _Frame, depth: float, cfg: BuildingConfig, rng, rooms: list,
                  close_ends: bool = True, back: bool = True) -> list:
    """Rooms of ``depth`` behind the whole wall of ``f``: dividers, back wall; their fronts' openings."""
    cuts = _partition(f.length, cfg.room_width_m, rng)
    openings = []
    for u0, u1 in zip(cuts[:-1], cuts[1:]):
        rooms.append(f.aabb(u0, 0.0, u1, depth))
        openings += _room_front(b, f, u0, u1, cfg, rng)
    for u in (cuts if close_ends else cuts[1:-1]):
        f.seg(b, u, 0.0, u, depth)
    if back:
        f.seg(b, 0.0, depth, f.length, depth)
    return openings


def _facade(b: _Builder, f: _Frame, cfg: BuildingConfig, rng) -> list:
    """Openings of an outer wall with no rooms behind: windows between solid piers, or none."""
    if rng.random() >= cfg.window_prob:
        return []
    out, u = [], _u(rng, (0.4, 1.2))
    while True:
        w = _u(rng, (1.2, 3.0))
        if u + w > f.length - 0.4:
            return out
        out.append((u, u + w, "glass"))
        u += w + _u(rng, (0.4, 1.0))


def _courtyard(b: _Builder, box, rng):
    """Trees, planters and benches in an inner courtyard (seen through its glass walls)."""
    x0, y0, x1, y1 = box[0] + 0.8, box[1] + 0.8, box[2] - 0.8, box[3] - 0.8
    for _ in range(int(rng.integers(2, 8))):
        if x1 - x0 < 1.0 or y1 - y0 < 1.0:
            return
        cx, cy = _u(rng, (x0 + 0.5, x1 - 0.5)), _u(rng, (y0 + 0.5, y1 - 0.5))
        if rng.random() < 0.6:
            r = _u(rng, (0.15, 0.5))
            if b.free((cx - r, cy - r, cx + r, cy + r), 0.3):
                b.boxes.append((cx - r, cy - r, cx + r, cy + r))
                b.circle(cx, cy, r)
        else:
            w, h = _u(rng, (1.2, 2.0)), _u(rng, (0.4, 0.6))
            if rng.random() < 0.5:
                w, h = h, w
            aabb = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
            if aabb[0] > x0 and aabb[2] < x1 and aabb[1] > y0 and aabb[3] < y1 and b.free(aabb, 0.3):
                b.boxes.append(aabb)
                b.box(cx, cy, w, h)


def _clutter_item(b: _Builder, f: _Frame, u: float, cw: float, max_depth: float, rng) -> bool:
    """One item against the wall of ``f`` at ``u`` (corridor side); False if it does not fit there."""
    kind = int(rng.choice(5, p=(0.25, 0.2, 0.2, 0.2, 0.15)))
    gap = _u(rng, (0.01, 0.06))
    if kind == 0:  # a box or a stack of boxes
        ln, dp = _u(rng, (0.3, 0.9)), _u(rng, (0.3, 0.6))
    elif kind == 1:  # a shelf or a rack seen as its posts
        ln, dp = _u(rng, (0.8, 2.5)), _u(rng, (0.3, 0.5))
    elif kind == 2:  # a bin
        ln = dp = 2 * _u(rng, (0.12, 0.3))
    elif kind == 3:  # a chair: four legs or a five-star base
        ln = dp = _u(rng, (0.45, 0.6))
    else:  # a fire extinguisher, a plant, a sign post
        ln = dp = 2 * _u(rng, (0.06, 0.15))
    if dp > max_depth or u - ln / 2 < 0 or u + ln / 2 > f.length:
        return False
    band = f.aabb(u - ln / 2 - 0.3, -cw, u + ln / 2 + 0.3, 0.0)  # the corridor stays passable beside it
    if not b.free(band):
        return False
    b.boxes.append(band)
    v0, v1 = -gap - dp, -gap
    x0, y0, x1, y1 = f.aabb(u - ln / 2, v0, u + ln / 2, v1)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    if kind == 0 or (kind == 1 and rng.random() < 0.6):
        b.box(cx, cy, x1 - x0, y1 - y0)
    elif kind == 1:
        r = _u(rng, (0.02, 0.035))
        n = max(1, int(round(ln / _u(rng, (0.8, 1.2)))))
        for t in np.linspace(u - ln / 2 + r, u + ln / 2 - r, n + 1):
            b.circle(*f.pt(t, v0 + r), r)
            b.circle(*f.pt(t, v1 - r), r)
    elif kind == 3:
        r, ang = _u(rng, (0.012, 0.02)), _u(rng, (0.0, 2 * np.pi))
        star = rng.random() < 0.5
        k = 5 if star else 4
        rad = ln / 2 - r if star else (ln / 2 - r) * np.sqrt(2) * 0.95
        for j in range(k):
            a = ang + 2 * np.pi * j / k
            px, py = cx + rad * np.cos(a), cy + rad * np.sin(a)
            b.circle(min(max(px, x0 + r), x1 - r), min(max(py, y0 + r), y1 - r), r)
    else:
        b.circle(cx, cy, min(x1 - x0, y1 - y0) / 2)
    return True


def building(cfg: BuildingConfig, rng) -> _Builder:
    b = _Builder()
    P, cw = _u(rng, cfg.perimeter_m), _u(rng, cfg.corridor_width_m)
    r = _u(rng, cfg.aspect)
    W = P / 2 / (1 + r)  # the loop's centre line: the rectangle [0, W] x [0, H]
    H = P / 2 - W
    c = cw / 2
    b.route = [(0.0, 0.0), (W, 0.0), (W, H), (0.0, H)]
    rooms: list = []
    walls: list = []  # (frame, clutter range along it)
    # outer corridor walls, counter-clockwise; away from the corridor is outwards
    for p0, d, ln in (((-c, -c), (1, 0), W + cw), ((W + c, -c), (0, 1), H + cw),
                      ((W + c, H + c), (-1, 0), W + cw), ((-c, H + c), (0, -1), H + cw)):
        f = _Frame(p0, d, (d[1], -d[0]), ln)
        if rng.random() < cfg.room_side_prob:
            openings = _rooms_behind(b, f, _u(rng, cfg.room_depth_m), cfg, rng, rooms)
        else:
            openings = _facade(b, f, cfg, rng)
        _wall(b, f, 0.0, ln, openings, rng)
        walls.append((f, (cw + 0.3, ln - cw - 0.3)))
    # the inner block [c, W - c] x [c, H - c] (W >= H): rooms, a glass courtyard or a solid core
    wi, hi = W - cw, H - cw
    lo = _Frame((c, c), (1, 0), (0, 1), wi)  # its lower wall; the block is above
    up = _Frame((c, H - c), (1, 0), (0, -1), wi)  # its upper wall; the block is below
    ends = [_Frame((c, c), (0, 1), (1, 0), hi), _Frame((W - c, c), (0, 1), (-1, 0), hi)]
    two_rows = hi >= 2 * cfg.room_depth_m[0]
    if hi >= 4.0 and wi >= 4.0 and rng.random() < cfg.courtyard_prob:
        for f in (lo, up, *ends):
            _wall(b, f, 0.0, f.length, [(0.4, f.length - 0.4, "glass")], rng)
        _courtyard(b, (c, c, W - c, H - c), rng)
    elif two_rows or hi >= cfg.room_width_m[0]:
        split = hi * _u(rng, (0.4, 0.6)) if two_rows else hi
        if two_rows:
            lo_open = _rooms_behind(b, lo, split, cfg, rng, rooms, close_ends=False)
            up_open = _rooms_behind(b, up, hi - split, cfg, rng, rooms, close_ends=False, back=False)
        else:  # one row through the block, each room's door on either side
            cuts = _partition(wi, cfg.room_width_m, rng)
            lo_open, up_open = [], []
            for u0, u1 in zip(cuts[:-1], cuts[1:]):
                rooms.append(lo.aabb(u0, 0.0, u1, hi))
                if rng.random() < 0.5:
                    lo_open += _room_front(b, lo, u0, u1, cfg, rng)
                else:
                    up_open += _room_front(b, up, u0, u1, cfg, rng)
            for u in cuts[1:-1]:
                lo.seg(b, u, 0.0, u, hi)
        _wall(b, lo, 0.0, wi, lo_open, rng)
        _wall(b, up, 0.0, wi, up_open, rng)
        for f in ends:
            _wall(b, f, 0.0, hi, [], rng)
    else:  # a core of shafts and stairs
        for f in (lo, up, *ends):
            _wall(b, f, 0.0, f.length, [], rng)
    for f in (lo, up, *ends):
        walls.append((f, (0.5, f.length - 0.5)))
    for room in rooms:
        _furnish(b, room, rng, int(rng.integers(1, 5)), (_desk, _wall_box, _round, _table), (0.4, 0.3, 0.15, 0.15))
    # clutter along the corridor walls, never narrowing the corridor below clutter_clear_m
    max_depth = cw - cfg.clutter_clear_m - 0.06
    if max_depth > 0.1:
        lengths = np.array([hi_ - lo_ for _, (lo_, hi_) in walls])
        lengths = np.maximum(lengths, 0.0)
        n = int(round(_u(rng, cfg.clutter_per_10m) * P / 10))
        placed = tries = 0
        while placed < n and tries < 20 * n and lengths.sum() > 0:
            tries += 1
            k = int(rng.choice(len(walls), p=lengths / lengths.sum()))
            f, (u_lo, u_hi) = walls[k]
            placed += _clutter_item(b, f, _u(rng, (u_lo, u_hi)), cw, max_depth, rng)
    return b


GENERATORS = {
    "apartment": lambda cfg, rng: apartment(cfg.apartment, rng),
    "office": lambda cfg, rng: office(cfg.office, rng),
    "warehouse": lambda cfg, rng: warehouse(cfg.warehouse, rng),
    "hall": lambda cfg, rng: hall(cfg.hall, rng),
    "corridor": lambda cfg, rng: corridor(cfg.corridor, rng),
    "building": lambda cfg, rng: building(cfg.building, rng),
}


def make_world(kind: str, cfg: WorldConfig, seed: int) -> World:
    """The world of ``kind`` built from ``seed`` (an int: the same seed, the same world)."""
    if kind not in GENERATORS:
        raise ConfigError(f"world kind {kind!r} unknown; known: {sorted(GENERATORS)}")
    rng = np.random.default_rng(np.random.SeedSequence(int(seed)))
    return GENERATORS[kind](cfg, rng).world(kind, int(seed))
