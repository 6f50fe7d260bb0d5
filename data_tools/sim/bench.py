"""Ray-casting benchmark: scans per second for 360 beams in a world of a few hundred objects.

Usage::

    python -m data_tools.sim.bench [--scans 20000] [--beams 360] [--kind office] [--seed 4] [--size 50]

Builds one world (by default a 50 m office: a corridor with about 20
furnished rooms, ~330 segments and ~80 circles), draws sensor poses from its
free space, and times ``raycast.cast`` (the polar sweep, all numba threads)
and, on fewer scans, brute force over every object, after a warm-up call that
compiles the kernels. The two must agree exactly. Wall-clock figures depend
on what else runs: the load average and the CPU time the process got are
printed with them.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numba
import numpy as np

from data_tools.sim.config import WORLD_KINDS, WorldConfig
from data_tools.sim.raycast import build_scene, cast
from data_tools.sim.trajectory import free_space
from data_tools.sim.worlds import make_world
from gridodom.cli import run_main
from gridodom.report import machine_info

__all__ = ["run_bench", "main"]


def run_bench(kind: str = "office", seed: int = 4, scans: int = 20000, beams: int = 360,
              max_range_m: float = 12.0, brute_scans: int = 1000, size_m: float = 50.0) -> dict:
    """Time the ray caster; returns a dict of the figures.

    ``size_m`` fixes the world's length (office, corridor) or width (the others)
    so that the default office has a few hundred segments.
    """
    wc = WorldConfig()
    for name in ("apartment", "warehouse", "hall"):
        getattr(wc, name).size_m = (size_m, size_m)
    wc.office.length_m = wc.corridor.length_m = (size_m, size_m)
    world = make_world(kind, wc, seed)
    fs = free_space(world, 0.1, 0.2)
    rng = np.random.default_rng(seed)
    cells = np.argwhere(fs.reachable)
    c = cells[rng.integers(0, len(cells), scans)]
    xy = fs.centres(c[:, 0], c[:, 1])
    poses = np.c_[xy, rng.uniform(-np.pi, np.pi, scans)]
    angles = -np.pi + np.arange(beams) * (2 * np.pi / beams)
    scene = build_scene(world.segments, world.circles)
    cast(scene, poses[:8], angles, max_range_m)  # compile / load the cached kernels
    cast(scene, poses[:8], angles, max_range_m, brute_force=True)
    load = os.getloadavg()[0]
    t, c = time.perf_counter(), time.process_time()
    r_sweep, _ = cast(scene, poses, angles, max_range_m)
    t_sweep, c_sweep = time.perf_counter() - t, time.process_time() - c
    nb = min(brute_scans, scans)
    t = time.perf_counter()
    r_brute, _ = cast(scene, poses[:nb], angles, max_range_m, brute_force=True)
    t_brute = time.perf_counter() - t
    same = np.array_equal(r_sweep[:nb], r_brute, equal_nan=True)
    return {
        "world": f"{kind} (seed {seed})",
        "segments": int(len(world.segments)),
        "circles": int(len(world.circles)),
        "beams": beams,
        "scans": scans,
        "scans_per_s": scans / t_sweep,
        "scans_per_cpu_s": scans / max(c_sweep, 1e-9),
        "load_average": load,
        "brute_scans_per_s": nb / t_brute,
        "rays_per_s": scans * beams / t_sweep,
        "hit_share": float(np.isfinite(r_sweep).mean()),
        "agree": bool(same),
        "threads": numba.get_num_threads(),
        "cpu": machine_info()["cpu"],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m data_tools.sim.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--scans", type=int, default=20000)
    p.add_argument("--beams", type=int, default=360)
    p.add_argument("--kind", default="office", choices=WORLD_KINDS)
    p.add_argument("--seed", type=int, default=4)
    p.add_argument("--max-range", type=float, default=12.0)
    p.add_argument("--size", type=float, default=50.0, help="world length / width in metres")
    args = p.parse_args(argv)
    r = run_bench(args.kind, args.seed, args.scans, args.beams, args.max_range, size_m=args.size)
    print(f"world {r['world']}: {r['segments']} segments, {r['circles']} circles; {r['beams']} beams, "
          f"max range {args.max_range:g} m, {r['hit_share']:.0%} of beams hit")
    print(f"polar sweep: {r['scans_per_s']:10.0f} scans/s ({r['rays_per_s'] / 1e6:.1f} M rays/s; "
          f"{r['scans_per_cpu_s']:.0f} scans per CPU-second)")
    print(f"brute force: {r['brute_scans_per_s']:10.0f} scans/s")
    print(f"results identical: {r['agree']}; {r['threads']} numba threads on {r['cpu']}, "
          f"{os.cpu_count()} cores, load average {r['load_average']:.1f} when it started")
    return 0 if r["agree"] else 1


if __name__ == "__main__":
    sys.exit(run_main(main))
