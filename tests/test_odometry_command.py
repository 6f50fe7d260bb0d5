"""python -m gridodom.odometry: a log, bag or data set in, a trajectory out, with or without a reference."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from data_tools.readers import read_input
from gridodom.cli import run_main
from gridodom.commands.odometry import choose_method, main, method_choice
from gridodom.errors import ConfigError, ValidationError
from gridodom.io import save_sequence, write_dataset
from tests.synthetic import make_sequence

STREAM_REASON = ("10 Hz stream: median 0.10 s between scans; the hybrid answers as the matcher does or better, "
                 "in a fraction of its time")
FAST = ["--set", "matcher.linear_window_m=0.25", "--set", "matcher.angular_window_deg=8", "--set",
        "matcher.resolution_m=0.04"]


def test_a_sequence_without_reference_gives_a_trajectory_and_estimates(tmp_path, capsys):
    seq = make_sequence(n=12, beams=180, seed=4, name="walk")
    bare = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps, seq.sensor)  # no reference, no odometry
    save_sequence(tmp_path / "walk.npz", bare)
    assert run_main(main, [str(tmp_path / "walk.npz"), "--out", str(tmp_path / "out"), "--no-progress", *FAST]) == 0
    printed = capsys.readouterr().out
    assert "method hybrid:" in printed and "real-time factor" in printed and "against the reference" not in printed
    # auto says what it chose and why; the time per scan leaves out the first step, which compiles
    assert f"auto: hybrid ({STREAM_REASON})" in printed
    assert "ms per scan after the first step (first step " in printed and "includes compiling)" in printed
    tum = np.loadtxt(tmp_path / "out" / "trajectories" / "walk.tum")
    assert tum.shape == (12, 8) and not (tmp_path / "out" / "trajectories" / "walk.ref.tum").exists()
    with open(tmp_path / "out" / "estimates" / "walk.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 11 and all(r["ok"] == "1" for r in rows)
    # the scans really were matched: the chained path ends where the true motion does
    ref_end = np.linalg.norm(seq.poses[-1, :2] - seq.poses[0, :2])
    assert np.linalg.norm(tum[-1, 1:3]) == pytest.approx(ref_end, abs=0.05)
    doc = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert doc["summary"]["steps"] == 11 and doc["summary"]["rms_trans_m"] is None
    assert doc["config"]["reason"] == STREAM_REASON
    # the map drawn from the estimate: the pair map_server reads, and the pictures
    maps = tmp_path / "out" / "maps"
    assert sorted(p.name for p in maps.iterdir()) == ["walk-trajectory.png", "walk.pgm", "walk.png", "walk.yaml"]
    meta = yaml.safe_load((maps / "walk.yaml").read_text())
    assert meta["image"] == "walk.pgm" and meta["resolution"] == 0.05 and meta["origin"][2] == 0.0
    header = (maps / "walk.pgm").read_bytes().split(b"\n", 4)
    w, h = map(int, header[2].split())
    assert header[0] == b"P5" and len(header[4]) == w * h
    # the room (8 m x 6 m) lies in the map, in the frame of the first pose: about 8 m / 0.05 m across, or more
    assert 8.0 / 0.05 <= max(w, h) <= 12.0 / 0.05
    img = np.frombuffer(header[4], np.uint8)
    assert (img == 0).sum() > 300 and (img == 254).sum() > 1000  # walls and free floor
    # the settings of the run, next to its outputs
    settings = json.loads((tmp_path / "out" / "settings.json").read_text())
    assert settings["method"] == {"requested": "auto", "run": "hybrid", "reason": STREAM_REASON}
    assert settings["input"] == str((tmp_path / "walk.npz").resolve()) and settings["overrides"] == FAST[1::2]
    assert settings["presets"] == {"hybrid": {"stream": {"passes": 1, "angular_step_factor": 1}}}
    assert settings["map_resolution_m"] == 0.05
    assert settings["matcher_config"]["matcher"]["linear_window_m"] == 0.25  # the override, resolved
    (record,) = settings["sequences"]
    assert record["beams"] == 180 and record["fov_deg"] == pytest.approx(360.0) and record["max_range_m"] == 12.0
    assert settings["skip"] == 1 and settings["max_steps"] is None and settings["gridodom_version"]
    assert settings["command"][:3] == ["gridodom", "odometry", str(tmp_path / "walk.npz")]


def test_map_resolution_and_no_map(tmp_path):
    seq = make_sequence(n=6, beams=180, seed=4, name="walk")
    save_sequence(tmp_path / "walk.npz", seq)
    args = [str(tmp_path / "walk.npz"), "--no-progress", "--no-plots", "--method", "csm", *FAST]
    assert main([*args, "--out", str(tmp_path / "a"), "--map-resolution", "0.1"]) == 0
    meta = yaml.safe_load((tmp_path / "a" / "maps" / "walk.yaml").read_text())
    assert meta["resolution"] == 0.1
    settings = json.loads((tmp_path / "a" / "settings.json").read_text())
    assert settings["method"]["reason"] == "--method csm" and settings["map_resolution_m"] == 0.1
    assert main([*args, "--out", str(tmp_path / "b"), "--no-map"]) == 0
    assert not (tmp_path / "b" / "maps").exists() and (tmp_path / "b" / "trajectories" / "walk.tum").exists()
    assert json.loads((tmp_path / "b" / "settings.json").read_text())["map_resolution_m"] is None
    with pytest.raises(ConfigError, match="--map-resolution"):
        main([*args, "--out", str(tmp_path / "c"), "--map-resolution", "0"])


def test_with_a_reference_the_figures_are_printed(tmp_path, capsys):
    write_dataset(tmp_path / "ds", [(make_sequence(n=10, beams=180, seed=5, name="r"), "test")])
    assert main([str(tmp_path / "ds"), "--out", str(tmp_path / "out"), "--no-progress", "--no-plots", *FAST]) == 0
    out = capsys.readouterr().out
    assert "against the reference: 0.0 % of the steps off" in out and "RMS 0.0" in out


def test_auto_picks_by_odometry_and_scan_interval():
    seq = make_sequence(n=5, beams=30)
    assert choose_method([seq], "ckpt.pt") == "hybrid"
    assert np.median(np.diff(seq.timestamps)) <= 0.5 and choose_method([seq], None) == "hybrid"  # the 10 Hz one
    sparse = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps * 20, seq.sensor)
    assert choose_method([sparse], None) == "hybrid"  # the keyframe hybrid: fewer failed steps than csm-wide
    # every k-th scan of a 10 Hz log is a keyframe log too: the interval counted is that between matched scans
    skip = int(np.ceil(0.6 / np.median(np.diff(seq.timestamps))))
    assert skip > 1 and choose_method([seq], None, skip=skip) == "hybrid"
    with pytest.raises(ValidationError, match="skip must be >= 1"):
        choose_method([seq], None, skip=0)
    with_odo = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps, seq.sensor, seq.poses, seq.poses)
    assert choose_method([with_odo], None) == "csm-odom-prior"
    # and why, in the words printed
    assert method_choice([seq], "ckpt.pt") == ("hybrid", "--checkpoint given")
    assert method_choice([with_odo], None) == ("csm-odom-prior", "every sequence has wheel odometry")
    assert method_choice([seq], None) == ("hybrid", STREAM_REASON)
    assert method_choice([seq], None, learned=False) == ("csm", "10 Hz stream: median 0.10 s between scans")
    assert method_choice([sparse], None) == ("hybrid", "keyframe log: median 2 s between scans; the hybrid fails "
                                                       "as few steps or fewer there")
    assert method_choice([sparse], None, learned=False) == ("csm-wide", "keyframe log: median 2 s between scans")
    slow = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps * 3, seq.sensor)
    assert method_choice([slow], None, learned=False) == ("csm", "3.33 Hz stream: median 0.30 s between scans")
    assert method_choice([slow], None, skip=2, learned=False) == ("csm-wide", "keyframe log: median 0.6 s between "
                                                                            "the scans matched")
    frozen = type(seq)(seq.name, seq.ranges, seq.angles, np.zeros(len(seq)), seq.sensor)
    assert method_choice([frozen], None).name == "hybrid" and "no interval" in method_choice([frozen], None).reason
    assert method_choice([frozen], None, learned=False).name == "csm-wide"


def test_bad_input_is_named(tmp_path):
    from gridodom.errors import ConfigError, GridodomError

    with pytest.raises(ConfigError, match="no such file"):
        read_input(tmp_path / "missing.log")
    (tmp_path / "b.bag").write_bytes(b"")
    with pytest.raises(GridodomError, match="b.bag"):
        read_input(tmp_path / "b.bag")
    from gridodom.cli import run_main

    assert run_main(main, [str(tmp_path / "x.npz"), "--out", str(tmp_path / "o")]) == 2


@pytest.mark.filterwarnings("ignore:.*scans outside the time range")
def test_a_ros2_bag_gives_the_same_trajectory_as_its_scans_in_a_data_set(tmp_path):
    pytest.importorskip("rosbags", reason="the ROS-bag reader is the 'ros' extra")
    from data_tools.rosbag import read_rosbag
    from tests.test_rosbag import make_bag

    bag = make_bag(tmp_path, "sqlite3")  # 6 scans, 4 of them inside the poses' time range
    write_dataset(tmp_path / "ds", [(read_rosbag(bag, "/scan", "/odom"), "test")])
    args = ["--no-progress", "--no-plots", "--method", "csm", *FAST]
    assert main([str(bag), "--scan-topic", "/scan", "--pose-topic", "/odom", "--out", str(tmp_path / "a"), *args]) == 0
    assert main([str(tmp_path / "ds"), "--out", str(tmp_path / "b"), *args]) == 0
    (a,), (b,) = (list((tmp_path / k / "trajectories").glob("*[!f].tum")) for k in "ab")
    assert a.read_text() == b.read_text() and len(a.read_text().splitlines()) == 4


def test_the_keyframe_hybrid_escalates_short_steps_to_the_wide_matcher():
    from gridodom.commands.odometry import build_method
    from gridodom.presets import KEYFRAME_SEARCH, hybrid_preset
    wide = hybrid_preset("keyframe-wide")
    keyframe = build_method("hybrid", "pretrained", sparse=True)
    assert keyframe.fallback is not None and keyframe.escalate_short_factor == wide["escalate_short_factor"] > 0
    assert keyframe.arbitrate_window_m == wide["arbitrate_window_m"] > 0  # unsure proposals: the scans choose
    # its network searches too, behind the coarse network's screen: one pass of its own a pair
    assert len(keyframe.network.starts) == len(wide["starts"]) > 1 and keyframe.network.heading_proposals == 2
    assert keyframe.network.proposer_passes == 1 and keyframe.network.passes == 1 and keyframe.network.search.proposes
    searching = build_method("network", "pretrained", sparse=True)
    assert len(searching.starts) > 1 and searching.agree_weight == KEYFRAME_SEARCH["agree_weight"] > 0
    assert searching.motion_start  # the previous step is a start too
    stream = build_method("hybrid", "pretrained", sparse=False)
    assert stream.fallback is None and stream.escalate_short_factor == stream.arbitrate_window_m == 0.0
    assert stream.network.starts is None
    # at 10 Hz one pass of the network, and a window of every heading: its answer is the full window's where that lies
    # inside it, whatever the pass count
    assert stream.network.passes == 1 and not stream.network.search.proposes and stream.angular_step_factor == 1
    # keyframe matches: the network alone on a 10 Hz stream (the shipped weights' record), not where it searches
    # and not as the hybrid's proposal (the CSM re-matches every pair)
    assert build_method("network", "pretrained", sparse=False).keyframe_m > 0
    assert searching.keyframe_m == keyframe.network.keyframe_m == stream.network.keyframe_m == 0.0


def test_fused_takes_the_robot_noise_of_the_matcher_config(tmp_path):
    from baselines.csm.config import CSMConfig
    from baselines.fusion import OdometryNoise
    from gridodom.commands.odometry import build_method
    from gridodom.config import save_config
    robot = OdometryNoise(trans_floor_m=0.002, trans_per_m=0.01, rot_floor_deg=0.05, rot_per_deg=0.02,
                          rot_deg_per_m=0.5)
    cfg = CSMConfig()
    path = save_config(tmp_path / "robot.yaml", type(cfg)(**{**vars(cfg), "matcher": type(cfg.matcher)(
        **{**vars(cfg.matcher), "odometry_noise": robot})}))
    assert build_method("fused", csm_config=str(path)).noise == robot
    assert build_method("fused").noise == OdometryNoise()


def test_streaming_with_the_keyframe_search_passes_each_step_on(monkeypatch):
    from gridodom.odometer import Odometer
    from gridodom.presets import KEYFRAME_SEARCH
    from gridodom.scan import Scan
    seq = make_sequence(n=4, beams=180, fov_deg=180.0, step_m=0.5, turn_deg=10.0, seed=6)
    odo = Odometer.from_pretrained(**KEYFRAME_SEARCH)  # what gridodom.odometry runs on keyframe logs, streaming
    priors = []
    inner = odo.estimator.estimate_pairs

    def spy(*a, prior=None, **kw):
        priors.append(prior)
        if prior is not None:  # the guess is the step before this one
            np.testing.assert_array_equal(prior[0], odo.last_step[0])
        return inner(*a, prior=prior, **kw)
    monkeypatch.setattr(odo.estimator, "estimate_pairs", spy)
    for k in range(len(seq)):
        odo.step(Scan(seq.ranges[k], seq.angles[k]))
    assert odo.estimator.motion_start and priors[0] is None and len(priors) == 3
    assert all(p is not None and p.shape == (1, 3) and np.all(np.isfinite(p)) for p in priors[1:])
    assert np.all(np.isfinite(odo.pose))


def test_the_benchmark_rows_name_the_presets_that_the_command_runs():
    import yaml

    from gridodom.presets import HYBRID_PRESETS, MATCHER_PRESETS, NETWORK_PRESETS
    rows = {m["name"]: m.get("args", {}) for m in yaml.safe_load(open("configs/benchmark.yaml"))["methods"]}
    assert rows["gridnet-universal-search"]["preset"] == "keyframe-search" in NETWORK_PRESETS
    assert rows["hybrid-universal-wide"]["preset"] == "keyframe-wide" in HYBRID_PRESETS  # the command's default
    assert rows["hybrid-coarse-wide"]["preset"] == "keyframe-coarse" in HYBRID_PRESETS
    assert {"wide-coarse", "wide-fine"} <= set(MATCHER_PRESETS) and rows["csm-bnb-wide"]["preset"] == "wide"
    assert rows["csm-bnb-odom-prior"]["preset"] == "csm-odom-prior" and "overrides" not in rows["csm-bnb-odom-prior"]
    for name, args in rows.items():  # no row copies a preset's values any more
        assert not {"starts", "fallback_coarse", "coarse_overrides"} & set(args), name


def test_a_preset_factory_builds_what_the_command_builds():
    from baselines.methods import csm, csm_coarse_to_fine
    from gridodom.commands.odometry import build_method
    a, b = csm(preset="csm-odom-prior"), build_method("csm-odom-prior")
    assert a.config == b.config
    w, v = csm_coarse_to_fine(preset="wide"), build_method("csm-wide")
    assert (w.coarse.config, w.fine.config) == (v.coarse.config, v.fine.config)
    with pytest.raises(ConfigError, match="unknown matcher preset 'nope'"):
        csm(preset="nope")


@pytest.mark.slow
def test_a_matcher_run_imports_no_torch(tmp_path):
    """The console script's odometry with a matcher loads neither torch nor torchvision (start-up time)."""
    save_sequence(tmp_path / "walk.npz", make_sequence(n=5, beams=180, seed=4, name="walk"))
    code = ("import json, sys; from gridodom.commands.entry import main; "
            f"rc = main(['odometry', {str(tmp_path / 'walk.npz')!r}, '--out', {str(tmp_path / 'out')!r}, "
            f"'--no-progress', '--method', 'csm', *{FAST!r}]); "
            "print(json.dumps({'rc': rc, 'loaded': [m for m in ('torch', 'torchvision') if m in sys.modules]}))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == {"rc": 0, "loaded": []}
    assert (tmp_path / "out" / "maps" / "walk.pgm").is_file()
