"""Inspection: summary figures worked out by hand, and the command writing a PNG."""

from __future__ import annotations

import numpy as np
import pytest

from data_tools import inspect as dinspect
from data_tools.inspect import format_table, summarize
from gridodom import se2
from gridodom.io import write_dataset
from gridodom.scan import Sequence
from tests.synthetic import make_sequence


def hand_sequence():
    # steps (in the frame of the previous pose): 1 m ahead; turn 90 deg after 1 m to the
    # left; turn 90 deg in place; 2 m ahead. |t| = 1, 1, 0, 2; |rot| = 0, 90, 90, 0 deg
    poses = np.array([[0, 0, 0], [1, 0, 0], [1, 1, np.pi / 2], [1, 1, -np.pi], [-1, 1, -np.pi]], float)
    ranges = np.ones((5, 4), np.float32)
    ranges[0, 0] = np.nan  # valid beams per scan: 3, 4, 4, 2, 4 -> median 4
    ranges[3, :2] = np.inf
    return Sequence("hand", ranges, np.linspace(-1, 1, 4), np.arange(5) * 0.5, poses=poses)


def test_summary_by_hand():
    row = summarize(hand_sequence(), "val")
    steps = se2.relative_steps(hand_sequence().poses)
    np.testing.assert_allclose(np.hypot(steps[:, 0], steps[:, 1]), [1, 1, 0, 2], atol=1e-12)
    assert row["name"] == "hand" and row["split"] == "val"
    assert (row["scans"], row["beams"], row["valid_beams_median"]) == (5, 4, 4.0)
    assert row["path_length_m"] == pytest.approx(4.0)  # 1 + 1 + 0 + 2
    assert row["step_median_m"] == pytest.approx(1.0)
    # 95th percentile of [0, 1, 1, 2], linear: position 0.95 * 3 = 2.85 -> 1 + 0.85 * (2 - 1)
    assert row["step_p95_m"] == pytest.approx(1.85)
    assert row["rot_median_deg"] == pytest.approx(45.0)  # of [0, 0, 90, 90]
    assert row["rot_p95_deg"] == pytest.approx(90.0)
    assert row["duration_s"] == pytest.approx(2.0)
    assert row["rate_hz"] == pytest.approx(2.0)  # 4 intervals in 2 s
    assert row["odometry"] is False


def test_summary_of_a_synthetic_sequence():
    seq = make_sequence(n=40, beams=90, step_m=0.1, turn_deg=3.0)
    row = summarize(seq)
    assert (row["scans"], row["beams"]) == (40, 90)
    assert row["valid_beams_median"] == 90  # a closed 8 x 6 m room, 12 m range: every beam hits
    assert row["duration_s"] == pytest.approx(3.9) and row["rate_hz"] == pytest.approx(10.0)
    # make_sequence: steps of 0.1 m * (1 + 0.2 N(0, 1)) clipped to [0.3, 2], 5 mm sideways
    assert 0.07 < row["step_median_m"] < 0.13
    assert row["path_length_m"] == pytest.approx(seq.path_length_m())
    assert row["rot_p95_deg"] <= 3.0 + 1e-9  # turn = 3 deg * sin(i / 7)


def test_summary_without_poses_and_single_scan():
    seq = Sequence("bare", np.ones((1, 3), np.float32), np.zeros(3), [0.0])
    row = summarize(seq)
    assert row["path_length_m"] is None and row["step_median_m"] is None and row["rate_hz"] is None
    table = format_table([row])
    assert table.splitlines()[2].startswith("| bare | - | 1 | 3 | 3 | - |")


def test_cli_prints_table_and_writes_png(tmp_path, capsys):
    a = make_sequence(n=20, name="room_a", seed=1)
    b = make_sequence(n=15, name="room_b", seed=2)
    write_dataset(tmp_path / "ds", [(a, "train"), (b, "test")])
    png = tmp_path / "maps.png"
    assert dinspect.main([str(tmp_path / "ds"), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "| room_a | train | 20 | 360 |" in out and "| room_b | test | 15 | 360 |" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert dinspect.main([str(tmp_path / "ds"), "--split", "test"]) == 0
    out = capsys.readouterr().out
    assert "room_b" in out and "room_a" not in out
