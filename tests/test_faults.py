"""Faults a user meets on their own run, at the command line: each test makes one row of results/faults.md
(the fault, what the command does, what is kept)."""

import dataclasses
import gzip
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

import gridodom.commands.odometry as od
from data_tools.odometry_faults import corrupt_odometry
from gridodom.cli import run_main
from gridodom.io import save_sequence
from tests.synthetic import make_sequence
from tests.test_resume import Remembering

LOGS = Path(__file__).resolve().parents[2] / "shared" / "data" / "carmen"
ACES = Path(__file__).resolve().parents[1] / "samples" / "aces-corrected.log.gz"
FAST = ["--no-progress", "--no-plots", "--no-map", "--max-steps", "6"]


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err  # one line, no traceback
    return err[0]


@pytest.fixture
def no_reading(monkeypatch):
    """Reading the input counts as work: the path checks come first."""
    def refuse(*a, **k):
        raise AssertionError("the input was read before the paths were checked")
    monkeypatch.setattr(od, "read_input", refuse)


def test_an_out_that_is_a_file_is_refused_before_any_work(tmp_path, capsys, no_reading):
    out = tmp_path / "taken"
    out.write_text("mine")
    assert run_main(od.main, [str(ACES), "--out", str(out), *FAST]) == 2
    assert "--out" in _one_line_error(capsys) and out.read_text() == "mine"
    assert run_main(od.main, [str(ACES), "--out", str(out / "sub"), *FAST]) == 2
    assert "is a file, not a folder" in _one_line_error(capsys)


def test_a_corrupt_checkpoint_is_one_line_naming_it_and_nothing_is_written(tmp_path, capsys, no_reading):
    from gridodom.checkpoint import PRETRAINED, resolve_checkpoint
    bad = tmp_path / "bad.pt"
    with zipfile.ZipFile(resolve_checkpoint(PRETRAINED)) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():  # the pickle damaged inside an intact archive: torch's unpickler trips
            data = src.read(item)
            dst.writestr(item, data[: len(data) // 3] if item.filename.endswith("data.pkl") else data)
    out = tmp_path / "o"
    assert run_main(od.main, [str(ACES), "--out", str(out), "--method", "network", "--checkpoint", str(bad),
                              *FAST]) == 2
    line = _one_line_error(capsys)
    assert str(bad) in line and "not a loadable" in line and not out.exists()


def test_a_truncated_log_names_the_flag_that_reads_its_intact_part(tmp_path, capsys):
    cut = tmp_path / "cut.log.gz"
    cut.write_bytes(ACES.read_bytes()[: 120_000])
    assert run_main(od.main, [str(cut), "--out", str(tmp_path / "o"), *FAST]) == 2
    line = _one_line_error(capsys)
    assert "--lenient" in line and "lenient=" not in line
    assert run_main(od.main, [str(cut), "--out", str(tmp_path / "o"), "--lenient", *FAST]) == 0


def test_the_matcher_command_given_a_raw_log_says_how_to_import_it(tmp_path, capsys):
    from baselines.csm.__main__ import main as csm_main
    assert run_main(csm_main, ["evaluate", "--data", str(ACES), "--out", str(tmp_path / "o")]) == 2
    line = _one_line_error(capsys)
    assert "gridodom import-carmen" in line and "allow_pickle" not in line and not (tmp_path / "o").exists()


def test_a_bag_with_one_laser_topic_needs_no_scan_topic(tmp_path, capsys):
    from tests.test_rosbag import make_bag
    bag = make_bag(tmp_path, "ros2")
    out = tmp_path / "o"
    assert run_main(od.main, [str(bag), "--out", str(out), "--method", "csm", "--no-progress", "--no-plots",
                              "--no-map"]) == 0
    assert "/scan (the bag's only LaserScan topic)" in capsys.readouterr().out
    assert json.loads((out / "settings.json").read_text())["sequences"][0]["scans"] > 1


def test_odometry_that_lies_is_named_and_auto_matches_the_scans_alone(tmp_path, capsys):
    seq = make_sequence(n=40, beams=180, step_m=0.1, seed=5)
    seq = dataclasses.replace(seq, odometry=seq.poses.copy())
    for name, s, run in (("true", seq, "csm-odom-prior"), ("scaled", corrupt_odometry(seq, scale=0.2), "hybrid")):
        path = save_sequence(tmp_path / f"{name}.npz", s)
        out = tmp_path / name
        assert run_main(od.main, [str(path), "--out", str(out), "--no-progress", "--no-plots", "--no-map"]) == 0
        settings = json.loads((out / "settings.json").read_text())
        assert settings["method"]["run"] == run, settings["method"]
    captured = capsys.readouterr()
    assert "barely moves the scans' path" in captured.err  # the warning
    assert "wheel odometry not used" in captured.out  # auto's reason
    # asked for by name, the odometry method is kept, guarded: pairs the scans disagree with are matched again
    assert run_main(od.main, [str(tmp_path / "scaled.npz"), "--out", str(tmp_path / "forced"), "--method",
                              "csm-odom-prior", "--no-progress", "--no-plots", "--no-map"]) == 0
    assert "every pair is matched again by csm" in capsys.readouterr().err


def test_a_stopped_run_keeps_its_estimates_and_a_rerun_ends_as_one_never_stopped(tmp_path, capsys, monkeypatch):
    seq = make_sequence(n=60, beams=60, seed=7)
    path = save_sequence(tmp_path / "s.npz", seq)
    stopper = {"after": 25}

    def build(name, *a, **k):
        return Remembering(stop_after=stopper.pop("after", None))
    monkeypatch.setattr(od, "build_method", build)
    args = ["--method", "csm", "--no-progress", "--no-plots", "--no-map", "--threads", "1"]
    assert run_main(od.main, [str(path), "--out", str(tmp_path / "o"), *args]) == 130
    err = capsys.readouterr().err
    assert "stopped after" in err and "synthetic.partial.npz" in err and "go on from there" in err
    kept = np.load(tmp_path / "o" / "estimates" / "synthetic.partial.npz")["est_rel"]
    assert 0 < len(kept) <= 25
    assert run_main(od.main, [str(path), "--out", str(tmp_path / "o"), *args]) == 0
    assert run_main(od.main, [str(path), "--out", str(tmp_path / "whole"), *args]) == 0
    a, b = ((tmp_path / d / "trajectories" / "synthetic.tum").read_text() for d in ("o", "whole"))
    assert a == b


def test_a_log_read_as_gzip_text_keeps_its_range_limit(tmp_path):
    # the reader's range rule (data_tools.carmen) seen from the command: a header that contradicts the scans
    lines = gzip.decompress(ACES.read_bytes()).decode().splitlines(keepends=True)
    edited = tmp_path / "aces-10m.log"
    edited.write_text("PARAM robot_front_laser_max 10\n" + "".join(lines))
    with pytest.warns(UserWarning, match="says max range 10 m"):
        (s,) = od.read_input(edited)
    assert np.nanmax(s.ranges) > 10.0
