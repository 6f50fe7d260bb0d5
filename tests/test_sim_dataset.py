"""Simulated data sets: determinism (hash of the output, twice), splits, metadata, commands."""

import hashlib
import json
from pathlib import Path

import numpy as np
import yaml

from data_tools import simulate
from data_tools.sim.bench import run_bench
from data_tools.sim.config import SimConfig, resolve
from data_tools.sim.dataset import plan_dataset, plan_split
from gridodom import se2
from gridodom.config import load_config
from gridodom.io import load_dataset

TINY = ["dataset.train.trajectories=2", "dataset.val.trajectories=1", "dataset.test.trajectories=1",
        "dataset.train.scans=[30, 40]", "dataset.val.scans=[30, 30]", "dataset.test.scans=[30, 30]",
        "world.people_share=0.5"]


def _args(out, *extra):
    args = ["--out", str(out), "--no-progress"]
    for o in TINY:
        args += ["--set", o]
    return args + list(extra)


def _tree_hash(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def test_same_config_and_seed_give_identical_bytes(tmp_path):
    assert simulate.main(_args(tmp_path / "a", "--seed", "5")) == 0
    assert simulate.main(_args(tmp_path / "b", "--seed", "5")) == 0
    assert simulate.main(_args(tmp_path / "c", "--seed", "6")) == 0
    files = sorted(p.name for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert "manifest.json" in files and "config.yaml" in files
    assert sum(f.endswith(".png") for f in files) == 4 and sum(f.endswith(".npz") for f in files) == 4
    assert _tree_hash(tmp_path / "a") == _tree_hash(tmp_path / "b")
    assert _tree_hash(tmp_path / "a") != _tree_hash(tmp_path / "c")


def test_dataset_content(tmp_path):
    out = tmp_path / "d"
    assert simulate.main(_args(out)) == 0
    ds = load_dataset(out)
    assert [len(ds.names(s)) for s in ("train", "val", "test")] == [2, 1, 1]
    seqs = ds.sequences("all")
    seeds = [s.extra["world_seed"] for s in seqs]
    assert len(set(seeds)) == len(seeds)  # every trajectory its own world: splits are disjoint
    for s in seqs:
        assert s.extra["world_kind"] in s.name and s.extra["moving_obstacles"] >= 0
        assert s.sensor.name == "rplidar-a2" and s.sensor.licence == "simulated, CC0"
        assert "data_tools.simulate" in s.sensor.source
        assert s.poses is not None and s.odometry is not None
        assert 30 <= len(s) <= 40
        np.testing.assert_allclose(np.diff(s.timestamps), 0.1)
        valid = np.isfinite(s.ranges)
        assert 0.5 < valid.mean() < 1.0
        assert np.nanmax(s.ranges) < 12.0 and np.nanmin(s.ranges) >= 0.15
        steps = se2.relative_steps(s.poses)
        assert np.linalg.norm(steps[:, :2], axis=1).max() <= 0.1 + 1e-9
    assert any(s.extra["moving_obstacles"] > 0 for s in seqs)
    man = json.loads((out / "manifest.json").read_text())
    assert man["source"]["generator"] == "data_tools.simulate"
    assert man["source"]["sensor_profile"]["name"] == "rplidar-a2"
    assert man["source"]["config"]["dataset"]["train"]["trajectories"] == 2
    # the written config reproduces the run
    cfg = load_config(SimConfig, out / "config.yaml")
    assert cfg.dataset.train.scans == (30, 40)
    assert yaml.safe_load((out / "config.yaml").read_text())["world"]["people_share"] == 0.5


def test_existing_output_needs_force(tmp_path, capsys):
    from gridodom.cli import run_main

    out = tmp_path / "e"
    assert simulate.main(_args(out, "--no-previews")) == 0
    assert not (out / "previews").exists()
    assert run_main(simulate.main, _args(out)) == 2
    assert "--force" in capsys.readouterr().err
    assert simulate.main(_args(out, "--force", "--set", "dataset.train.trajectories=1")) == 0
    assert len(load_dataset(out).entries) == 3
    assert len(list(out.glob("*.npz"))) == 3  # the old files went with the old manifest


def test_bad_config_is_a_clear_error(capsys):
    from gridodom.cli import run_main

    assert run_main(simulate.main, ["--out", "/tmp/never", "--set", "sensor.profile=nope"]) == 2
    assert "unknown sensor profile" in capsys.readouterr().err


def test_splits_are_stable_and_kinds_cycle():
    res = resolve(load_config(SimConfig, None, []))
    more = resolve(load_config(SimConfig, None, ["dataset.train.trajectories=20"]))
    # the test worlds do not depend on how many training worlds there are
    assert plan_split(res, "test") == plan_split(more, "test")
    jobs = plan_dataset(res)
    assert len(jobs) == 14 + 3 + 4
    test_kinds = {j.kind for j in plan_split(res, "test")}
    assert test_kinds == {"apartment", "office", "warehouse", "hall"}
    assert sum(j.people for j in plan_split(res, "train")) == round(0.25 * 14)


def test_bench_agrees_with_brute_force():
    r = run_bench(scans=200, brute_scans=50, size_m=20.0)
    assert r["agree"] and r["scans_per_s"] > 0 and r["segments"] > 20
