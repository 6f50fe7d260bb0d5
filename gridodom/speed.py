"""Timing primitives for the speed benchmarks: scans of a known room, a best-of rate, the rasterizer's and the
network's throughput. No I/O; the ``gridodom bench`` command and ``python -m baselines.scan1d bench`` call these."""

from __future__ import annotations

import time

import numpy as np

from gridodom.encoders import Encoder
from gridodom.grid import GridSpec
from gridodom.odometer import NetworkEstimator
from gridodom.raster import rasterize

__all__ = ["room_scans", "rate", "bench_raster", "bench_inference", "count_passes"]


def room_scans(n: int, beams: int = 360, seed: int = 0, width_m: float = 10.0, height_m: float = 8.0):
    """(n, beams) ranges and angles of a robot wandering in a rectangular room (exact ray casts)."""
    rng = np.random.default_rng(seed)
    angles = np.broadcast_to(-np.pi + np.arange(beams) * (2 * np.pi / beams), (n, beams))
    x = rng.uniform(-width_m / 2 + 1, width_m / 2 - 1, n)[:, None]
    y = rng.uniform(-height_m / 2 + 1, height_m / 2 - 1, n)[:, None]
    th = rng.uniform(-np.pi, np.pi, n)[:, None]
    c, s = np.cos(angles + th), np.sin(angles + th)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (width_m / 2 - x) / c, (-width_m / 2 - x) / c)
        ty = np.where(s > 0, (height_m / 2 - y) / s, (-height_m / 2 - y) / s)
    r = np.minimum(np.abs(tx), np.abs(ty))
    return r.astype(np.float32), angles.astype(np.float32).copy()


def rate(fn, items: int, repeats: int = 3) -> float:
    """Best items/s over ``repeats`` calls after one warm-up call."""
    fn()
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = max(best, items / (time.perf_counter() - t))
    return best


def bench_raster(spec: GridSpec, n: int = 4096, beams: int = 360) -> float:
    """Scans per second of ``rasterize`` (output buffer reused, as the loaders do)."""
    r, a = room_scans(n, beams)
    out = np.empty((n, spec.size_cells, spec.size_cells), np.uint8)
    return rate(lambda: rasterize(r, a, spec, out=out), n)


def bench_inference(model, encoder: Encoder, pairs: int = 1024, precision: str = "fp32",
                    batch_size: int | None = None) -> float:
    """Pairs per second of batched estimation, rasterization included."""
    est = NetworkEstimator(model, encoder, np.zeros(3), np.ones(3), precision=precision, batch_size=batch_size)
    r, a = room_scans(pairs + 1)
    return rate(lambda: est.estimate_pairs(r[:-1], a[:-1], r[1:], a[1:]), pairs, repeats=2)


def count_passes(est) -> dict:
    """Wrap ``est._predict`` (behind ``predict_encoded``) and ``est.predict_warped`` (a ``NetworkEstimator``'s) so
    that the rows of pairs they run through the network are counted in the returned ``{"rows": n,
    "proposer_rows": m}`` (a warping model's pass counts as one, though it costs a head, not the whole network);
    ``proposer_rows``: the rows of its proposer network (``proposer_network``; 0 without one)."""
    seen = {"rows": 0, "proposer_rows": 0}

    def counting(inner, key):
        def counted(x, *rest):
            seen[key] += len(x)
            return inner(x, *rest)
        return counted
    est._predict = counting(est._predict, "rows")
    est.predict_warped = counting(est.predict_warped, "rows")
    proposer = est.proposer_network() if hasattr(est, "proposer_network") else None
    if proposer is not None:
        proposer._predict = counting(proposer._predict, "proposer_rows")
        proposer.predict_warped = counting(proposer.predict_warped, "proposer_rows")
    return seen
