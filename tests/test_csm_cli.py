"""Smoke tests of ``python -m baselines.csm evaluate|bench`` on a tiny synthetic dataset."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from baselines.csm.__main__ import main
from baselines.csm.bench import bench_table, run_bench
from baselines.csm.config import CSMConfig
from gridodom.cli import run_main
from gridodom.config import load_config
from gridodom.io import write_dataset
from tests.synthetic import make_sequence

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--set", "matcher.linear_window_m=0.25", "--set", "matcher.angular_window_deg=8",
        "--resolution-m", "0.04", "--sigma-m", "0.04"]


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("csmdata")
    seqs = [(make_sequence(n=8, beams=180, fov_deg=180.0, seed=1, name="room-a"), "test"),
            (make_sequence(n=6, beams=180, fov_deg=180.0, seed=2, name="room-b"), "test")]
    write_dataset(root, seqs, "csm cli test")
    return root


def test_evaluate_writes_design_files(data, tmp_path, capsys):
    out = tmp_path / "run"
    rc = run_main(main, ["evaluate", "--data", str(data), "--out", str(out), "--no-progress",
                         "--max-steps", "4", *FAST])
    assert rc == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["method"] == "csm-bnb"
    assert doc["config"]["resolution_m"] == 0.04 and doc["config"]["linear_window_m"] == 0.25
    assert [r["name"] for r in doc["sequences"]] == ["room-a", "room-b"]
    assert all(r["steps"] == 4 for r in doc["sequences"])
    assert doc["summary"]["rms_trans_m"] < 0.02 and doc["summary"]["fail_rate"] == 0.0
    assert doc["summary"]["nees_mean"] is not None
    for name in ("room-a", "room-b"):
        assert (out / "trajectories" / f"{name}.tum").is_file()
        assert (out / "trajectories" / f"{name}.ref.tum").is_file()
        assert (out / "trajectories" / f"{name}.png").is_file()
    assert "csm-bnb" in (out / "metrics.md").read_text()
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["matcher"]["sigma_m"] == 0.04
    assert "csm-bnb" in capsys.readouterr().out


def test_evaluate_exhaustive_and_karto_same_steps(data, tmp_path):
    pytest.importorskip("karto_scanmatcher")
    out = tmp_path / "run"
    rc = run_main(main, ["evaluate", "--data", str(data), "--out", str(out), "--no-progress", "--no-plots",
                         "--method", "exhaustive", "--skip", "2", "--sequence", "room-a", "--karto", *FAST])
    assert rc == 0
    a = json.loads((out / "metrics.json").read_text())
    k = json.loads((out / "karto" / "metrics.json").read_text())
    assert a["method"] == "csm-exhaustive" and k["method"] == "karto"
    assert a["skip"] == k["skip"] == 2
    assert [r["steps"] for r in a["sequences"]] == [r["steps"] for r in k["sequences"]] == [3]
    assert k["config"]["resolution_m"] == CSMConfig().karto.resolution_m


def test_bad_override_is_a_clean_error(data, tmp_path, capsys):
    rc = run_main(main, ["evaluate", "--data", str(data), "--out", str(tmp_path), "--set", "matcher.nope=1"])
    assert rc == 2
    assert "nope" in capsys.readouterr().err
    rc = run_main(main, ["evaluate", "--data", str(data), "--out", str(tmp_path), "--set",
                         "matcher.resolution_m=-1"])
    assert rc == 2


def test_shipped_config_loads():
    cfg = load_config(CSMConfig, ROOT / "configs" / "csm.yaml")
    assert cfg.matcher.method == "bnb" and cfg.matcher.refine


def test_bench_rows(data):
    from gridodom.io import load_dataset

    seq = load_dataset(data).load("room-a")
    scen = {"tiny": dict(linear_window_m=0.2, angular_window_deg=5.0, resolution_m=0.05, sigma_m=0.05,
                         refine=False)}
    rows = run_bench(seq, CSMConfig(), pairs=3, exhaustive_pairs=2, karto=False, scenarios=scen,
                     log=lambda *a: None)
    assert [r["setting"] for r in rows] == ["tiny", "configured (evaluation settings)"]
    for r in rows:
        assert r["agree"] and r["bnb_ms"] > 0 and r["exhaustive_ms"] > 0
        assert r["throughput_per_s"] > 1e6 and np.isnan(r["karto_ms"])
    text = bench_table(rows)
    assert text.count("\n") == 4 and "| tiny |" in text


def test_evaluate_calibrates_the_covariance_on_another_split(tmp_path, capsys):
    root = tmp_path / "ds"
    write_dataset(root, [(make_sequence(n=6, beams=180, fov_deg=180.0, seed=3, name="v"), "val"),
                         (make_sequence(n=6, beams=180, fov_deg=180.0, seed=4, name="t"), "test")], "cal test")
    base = ["evaluate", "--data", str(root), "--no-progress", "--no-plots", *FAST]
    assert run_main(main, [*base, "--out", str(tmp_path / "raw")]) == 0
    assert run_main(main, [*base, "--out", str(tmp_path / "cal"), "--calibrate-split", "val"]) == 0
    raw = json.loads((tmp_path / "raw" / "metrics.json").read_text())
    cal = json.loads((tmp_path / "cal" / "metrics.json").read_text())
    c = cal["config"]["covariance_calibration"]
    assert c["split"] == "val" and c["scale"] > 0 and "covariance x" in capsys.readouterr().out
    # same poses, covariance times the scale fitted on the val sequence: NEES divides by it
    assert cal["summary"]["rms_trans_m"] == raw["summary"]["rms_trans_m"]
    assert cal["summary"]["nees_mean"] == pytest.approx(raw["summary"]["nees_mean"] / c["scale"], rel=1e-9)
    assert run_main(main, [*base, "--out", str(tmp_path / "x"), "--calibrate-split", "test"]) == 2
    assert "evaluated split itself" in capsys.readouterr().err
