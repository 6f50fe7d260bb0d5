"""Heading proposals for a pair of scans from the directions of their walls: no network pass, no search.

Each scan's points give a histogram of line directions (the direction from
each point's left neighbour to its right one, modulo 180 deg, where the two
lie close). Turning the robot by ``dtheta`` shifts scan 2's histogram by
``-dtheta``, so the circular cross-correlation of the two histograms peaks at
the turn (modulo 180 deg: a building's walls look the same after a half
turn, and a rectangular one's after a quarter turn too, so the best few peaks
are proposed, not one). Cheap enough to run on every pair before the
network's keyframe search (``gridodom.odometer.NetworkEstimator``, the
``heading_proposals`` search option), which then starts only near these
headings instead of across the whole range of turns.
"""

from __future__ import annotations

import numpy as np

from gridodom.errors import ValidationError

__all__ = ["HEADING_BINS", "direction_histograms", "heading_proposals"]

HEADING_BINS = 180  # 1 deg bins over the 180 deg of line directions
NEIGHBOUR_GAP_M = 0.5  # a point's two neighbours further apart than this span a gap, not a wall
MIN_SEGMENTS = 10  # a scan with fewer wall directions than this proposes nothing


def direction_histograms(ranges, angles, smooth_bins: float = 2.0) -> np.ndarray:
    """(M, HEADING_BINS) histograms of the wall directions of M scans ((M, B) ranges / angles, NaN: none),
    smoothed circularly by a Gaussian of ``smooth_bins``; a row of zeros where a scan has too few."""
    r, a = np.asarray(ranges, np.float64), np.asarray(angles, np.float64)
    if r.ndim != 2 or r.shape != a.shape:
        raise ValidationError(f"direction_histograms: ranges and angles must be (M, B) alike, got {r.shape}, "
                              f"{a.shape}")
    m = len(r)
    ok = np.isfinite(r) & np.isfinite(a) & (r > 0)
    x, y = np.where(ok, r * np.cos(a), np.nan), np.where(ok, r * np.sin(a), np.nan)
    dx, dy = x[:, 2:] - x[:, :-2], y[:, 2:] - y[:, :-2]  # from beam b - 1 to beam b + 1, at beam b
    with np.errstate(invalid="ignore"):
        d = np.hypot(dx, dy)
        use = ok[:, 1:-1] & (d > 1e-3) & (d < NEIGHBOUR_GAP_M)
    phi = np.mod(np.arctan2(dy, dx), np.pi)
    b = np.minimum((np.where(use, phi, 0.0) * (HEADING_BINS / np.pi)).astype(np.int64), HEADING_BINS - 1)
    rows = np.broadcast_to(np.arange(m)[:, None], b.shape)
    h = np.zeros((m, HEADING_BINS))
    np.add.at(h, (rows[use], b[use]), 1.0)
    h[h.sum(1) < MIN_SEGMENTS] = 0.0
    if smooth_bins > 0:
        k = np.arange(HEADING_BINS)
        k = np.minimum(k, HEADING_BINS - k)
        kernel = np.exp(-0.5 * (k / smooth_bins) ** 2)
        h = np.fft.irfft(np.fft.rfft(h, axis=1) * np.fft.rfft(kernel), HEADING_BINS, axis=1)
    return h


def heading_proposals(ranges0, angles0, ranges1, angles1, k: int, min_separation_deg: float = 10.0) -> np.ndarray:
    """(M, k) turns (rad, in [-pi/2, pi/2)) of M pairs of scans, best first: the ``k`` highest peaks of the
    cross-correlation of their wall directions at least ``min_separation_deg`` apart (module docstring); NaN
    where a scan has too few walls or the correlation fewer peaks."""
    if int(k) < 1:
        raise ValidationError(f"heading_proposals: k must be >= 1, got {k}")
    h0, h1 = direction_histograms(ranges0, angles0), direction_histograms(ranges1, angles1)
    if h0.shape != h1.shape:
        raise ValidationError(f"heading_proposals: {len(h0)} scans 1 but {len(h1)} scans 2")
    # c[d] = sum_phi h1[phi] h0[phi + d]: peaks at the turn d
    c = np.fft.irfft(np.fft.rfft(h0, axis=1) * np.conj(np.fft.rfft(h1, axis=1)), HEADING_BINS, axis=1)
    peak = (c >= np.roll(c, 1, axis=1)) & (c >= np.roll(c, -1, axis=1)) & (c > 0)
    deg = (np.arange(HEADING_BINS) * (180.0 / HEADING_BINS) + 90.0) % 180.0 - 90.0
    out = np.full((len(c), int(k)), np.nan)
    for n in range(len(c)):
        cand = np.flatnonzero(peak[n])
        cand = cand[np.argsort(-c[n, cand], kind="stable")]
        got: list[float] = []
        for d in deg[cand]:
            if all(abs((d - g + 90.0) % 180.0 - 90.0) >= min_separation_deg for g in got):
                got.append(float(d))
                if len(got) == k:
                    break
        out[n, : len(got)] = np.radians(got)
    return out
