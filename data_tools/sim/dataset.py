"""Simulated sequences and data sets: world, trajectory, people, sensor, in that order.

Seeds: the root seed ``cfg.seed`` makes a ``numpy.random.SeedSequence``; it
spawns one child per split (train, val, test) and each split child one child
per world, whose first 32-bit word is the world's seed. A world seed alone
reproduces the world, its trajectory, its people and its scans (it spawns the
streams of each stage; the fifth stream draws the trajectory's scanner when
``sensor.randomise`` is on, so that switching it on changes no other stream). Because every trajectory has its own world, the
splits never share a world; and a split's worlds do not change when another
split gets more or fewer.

World kinds are cycled over the worlds of a split (offset by the split, so
that small splits see different kinds); the worlds with people are the
``round(people_share * n)`` first of a low-discrepancy order, so they do not
follow the kind cycle.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from data_tools.sim.config import Resolved
from data_tools.sim.people import walk_people
from data_tools.sim.raycast import build_scene, cast, cast_with_glass
from data_tools.sim.render import render_preview
from data_tools.sim.sensors import beam_angles, draw_sensor, observe, sensor_info
from data_tools.sim.trajectory import drive_trajectory, free_space, noisy_odometry
from data_tools.sim.worlds import World, make_world
from gridodom.config import save_config, to_dict
from gridodom.io import SPLITS, Dataset, atomic_write_bytes, write_dataset
from gridodom.scan import Sequence

__all__ = ["Job", "Simulated", "plan_split", "plan_dataset", "simulate_sequence", "iter_dataset",
           "build_dataset", "LICENCE"]

LICENCE = "simulated, CC0"
_GOLDEN = 0.6180339887498949


@dataclass(frozen=True)
class Job:
    """One trajectory to simulate: its name, split, world kind and seed."""

    name: str
    split: str
    index: int
    kind: str
    world_seed: int
    people: bool


@dataclass(frozen=True)
class Simulated:
    sequence: Sequence
    world: World
    people: np.ndarray  # (N, K, 3) moving circles per scan
    title: str


def plan_split(res: Resolved, split: str) -> list[Job]:
    """The jobs of one split, in order."""
    cfg = res.cfg
    s = SPLITS.index(split)
    n = getattr(cfg.dataset, split).trajectories
    if n == 0:
        return []
    children = np.random.SeedSequence(cfg.seed).spawn(len(SPLITS))[s].spawn(n)
    kinds = cfg.world.kinds
    order = np.argsort([((j + 1) * _GOLDEN + 0.37 * s) % 1.0 for j in range(n)], kind="stable")
    with_people = set(order[: int(round(cfg.world.people_share * n))].tolist())
    if cfg.world.people_count[1] == 0:
        with_people = set()
    jobs = []
    for j, child in enumerate(children):
        kind = kinds[(j + s) % len(kinds)]
        seed = int(child.generate_state(1, np.uint32)[0])
        jobs.append(Job(f"{cfg.dataset.name}-{split}{j:02d}-{kind}", split, j, kind, seed, j in with_people))
    return jobs


def plan_dataset(res: Resolved) -> list[Job]:
    return [job for split in SPLITS for job in plan_split(res, split)]


def simulate_sequence(res: Resolved, job: Job, source: str = "data_tools.simulate") -> Simulated:
    """Simulate the trajectory of ``job``: deterministic in (config, job)."""
    cfg, sensor, robot = res.cfg, res.sensor, res.robot
    world = make_world(job.kind, cfg.world, job.world_seed)
    # spawn(5)[:4] are spawn(4): the streams of a data set without randomisation are unchanged
    traj_ss, people_ss, sensor_ss, odom_ss, draw_ss = np.random.SeedSequence(job.world_seed).spawn(5)
    randomised = cfg.sensor.randomise.enabled
    if randomised:
        sensor = draw_sensor(sensor, cfg.sensor.randomise, np.random.default_rng(draw_ss))
    traj_rng = np.random.default_rng(traj_ss)
    fs = free_space(world, cfg.trajectory.planning_resolution_m, robot.radius_m)
    lo, hi = getattr(cfg.dataset, job.split).scans
    n = int(traj_rng.integers(lo, hi + 1))
    poses = drive_trajectory(world, fs, n, sensor.rate_hz, cfg.trajectory, robot.radius_m, traj_rng)
    people_rng = np.random.default_rng(people_ss)
    k = int(people_rng.integers(cfg.world.people_count[0], cfg.world.people_count[1] + 1)) if job.people else 0
    people = walk_people(fs, poses[:, :2], sensor.rate_hz, k, cfg.world.people_radius_m,
                         cfg.world.people_speed_mps, robot.radius_m, people_rng)
    sensor_rng = np.random.default_rng(sensor_ss)
    angles = beam_angles(sensor, n, sensor_rng)
    if world.glass.any():
        scene = build_scene(world.segments[~world.glass], world.circles)
        true, cos_inc = cast_with_glass(scene, build_scene(world.segments[world.glass]), poses, angles,
                                        sensor.max_range_m, people, cfg.world.glass_return_deg)
    else:
        scene = build_scene(world.segments, world.circles)
        true, cos_inc = cast(scene, poses, angles, sensor.max_range_m, people)
    ranges = observe(true, cos_inc, sensor, sensor_rng)
    odometry = noisy_odometry(poses, cfg.trajectory, np.random.default_rng(odom_ss))
    extra = {
        "simulator": "data_tools.sim",
        "world_kind": job.kind,
        "world_seed": job.world_seed,
        "world_index": job.index,
        "root_seed": cfg.seed,
        "moving_obstacles": k,
        "segments": int(len(world.segments)),
        "circles": int(len(world.circles)),
        "robot_radius_m": robot.radius_m,
    }
    # keys only where they say something, so that data sets without them keep their bytes
    if world.glass.any():
        extra["glass_segments"] = int(world.glass.sum())
    if randomised:
        extra["sensor_profile"] = dataclasses.asdict(sensor)  # the scanner drawn for this trajectory
    seq = Sequence(job.name, ranges, angles.astype(np.float32), np.arange(n) / sensor.rate_hz,
                   sensor_info(sensor, source, LICENCE), poses, odometry, extra)
    title = (f"{job.name}: {n} scans, {seq.path_length_m():.0f} m"
             + (f", {k} people" if k else "") + f" (seed {job.world_seed})")
    return Simulated(seq, world, people, title)


def _source(res: Resolved, config_label: str) -> str:
    sensor = f"randomised from {res.sensor.name}" if res.cfg.sensor.randomise.enabled else res.sensor.name
    return f"data_tools.simulate (config {config_label or 'defaults'}, seed {res.cfg.seed}, sensor {sensor})"


def iter_dataset(res: Resolved, jobs: list[Job] | None = None, config_label: str = "",
                 previews: Path | None = None, progress: bool = False) -> Iterator[tuple[Sequence, str]]:
    """Simulate ``jobs`` (default: all) one at a time, yielding (sequence, split); PNGs into ``previews``."""
    from tqdm import tqdm

    jobs = plan_dataset(res) if jobs is None else jobs
    for job in tqdm(jobs, desc="simulate", unit="seq", disable=not progress):
        sim = simulate_sequence(res, job, _source(res, config_label))
        if previews is not None:
            atomic_write_bytes(Path(previews) / f"{job.name}.png",
                               render_preview(sim.world, sim.sequence.poses, sim.people, sim.title))
        yield sim.sequence, job.split


def build_dataset(res: Resolved, out, config_label: str = "", previews: bool = True,
                  progress: bool = False) -> Dataset:
    """Write the data set of ``res`` into ``out`` (sequences, manifest, ``config.yaml``, ``previews/``).

    Sequences are simulated and written one at a time (memory stays that of
    one sequence). Same config and seed, same bytes.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    save_config(out / "config.yaml", res.cfg)
    source = {
        "generator": "data_tools.simulate",
        "config_file": config_label,
        "seed": res.cfg.seed,
        "config": to_dict(res.cfg),
        "sensor_profile": dataclasses.asdict(res.sensor),
        "robot_profile": dataclasses.asdict(res.robot),
        "licence": LICENCE,
    }
    # write_dataset only iterates its input once, so a generator keeps one sequence in memory
    return write_dataset(out, iter_dataset(res, None, config_label, out / "previews" if previews else None,
                                           progress), res.cfg.dataset.description, source)

