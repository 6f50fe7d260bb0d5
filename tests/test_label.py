"""``gridodom.label``: labels from the scans alone, confident steps only, reference never read."""

import dataclasses

import numpy as np
import pytest

from gridodom import se2
from gridodom.cli import run_main
from gridodom.commands.label import LabelRules, label, label_steps, main, segments
from gridodom.commands.odometry import build_method
from gridodom.errors import DataFormatError
from gridodom.io import load_dataset, write_dataset
from tests.synthetic import make_sequence


@pytest.fixture(scope="module")
def seq():
    return make_sequence(n=30, beams=180, step_m=0.08, turn_deg=2.0, noise_m=0.005, seed=3, name="room")


def test_segments_are_runs_of_kept_steps():
    kept = np.array([1, 1, 1, 0, 1, 1, 1, 1, 0, 0, 1], bool)
    assert segments(kept, 3) == [(0, 3), (4, 8)]  # steps 0-2 join scans 0-3, steps 4-7 scans 4-8
    assert segments(kept, 5) == [(4, 8)]
    assert segments(np.zeros(4, bool), 2) == []


def test_labels_follow_the_motion_and_never_read_the_reference(seq, tmp_path):
    garbage = dataclasses.replace(seq, poses=np.random.default_rng(0).normal(size=seq.poses.shape))
    written = label([(garbage, "train")], tmp_path / "labels", method="csm")
    assert len(written) == 1 and written[0][1] == "train"
    out = written[0][0]
    assert len(out) == len(seq)  # every step confident in a clean room
    truth = se2.relative_steps(seq.poses)
    err = se2.relative(truth, se2.relative_steps(out.poses))
    assert np.abs(err[:, :2]).max() < 0.02 and np.degrees(np.abs(err[:, 2])).max() < 0.5
    again = label([(seq, "train")], tmp_path / "labels2", method="csm")[0][0]
    np.testing.assert_array_equal(again.poses, out.poses)  # the same labels whatever the reference says
    ds = load_dataset(tmp_path / "labels")
    assert [e.split for e in ds.entries] == ["train"] and ds.source["labelled_by"] == "csm"


def test_broken_scans_split_the_labels_into_segments(seq, tmp_path):
    ranges = seq.ranges.copy()
    ranges[14:16] = 0.0  # two scans with no returns: their steps fail
    broken = dataclasses.replace(seq, ranges=ranges)
    steps = label_steps(build_method("csm"), broken, LabelRules())
    assert steps.failed[13:16].all() and steps.kept[:13].all() and steps.kept[16:].all()
    written = label([(broken, "train")], tmp_path / "seg", method="csm", rules=LabelRules(min_segment_scans=5))
    assert [len(s) for s, _ in written] == [14, 14]
    assert [s.name for s, _ in written] == ["room-label00", "room-label01"]


def test_a_log_with_no_usable_match_writes_nothing(seq, tmp_path):
    empty = dataclasses.replace(seq, ranges=np.zeros_like(seq.ranges))
    with pytest.raises(DataFormatError, match="no usable matches"):
        label([(empty, "train")], tmp_path / "none", method="csm")
    assert not (tmp_path / "none").exists()


def test_command_keeps_the_data_sets_splits(seq, tmp_path, capsys):
    val = make_sequence(n=15, beams=180, step_m=0.08, seed=4, name="hall")
    write_dataset(tmp_path / "ds", [(seq, "train"), (val, "val"), (make_sequence(n=12, seed=5, name="t"), "test")])
    assert run_main(main, [str(tmp_path / "ds"), "--out", str(tmp_path / "lab"), "--method", "csm",
                           "--split", "train,val", "--score-against-reference"]) == 0
    ds = load_dataset(tmp_path / "lab")
    assert sorted((e.name, e.split) for e in ds.entries) == [("hall-label00", "val"), ("room-label00", "train")]
    printed = capsys.readouterr().out
    assert "kept 29 of 29 steps" in printed and "against the reference" in printed


def test_to_split_moves_every_label(seq, tmp_path):
    write_dataset(tmp_path / "ds", [(seq, "test")])
    assert main([str(tmp_path / "ds"), "--out", str(tmp_path / "lab"), "--method", "csm", "--to-split", "train"]) == 0
    assert [e.split for e in load_dataset(tmp_path / "lab").entries] == ["train"]


def test_auto_labels_without_odometry_that_the_scans_contradict(tmp_path, caplog):
    import dataclasses
    import logging

    from data_tools.odometry_faults import corrupt_odometry
    from tests.synthetic import make_sequence
    seq = make_sequence(n=40, beams=180, step_m=0.1, seed=5)
    seq = dataclasses.replace(seq, odometry=seq.poses.copy())
    with caplog.at_level(logging.INFO, logger="gridodom.commands.label"):
        label([(seq, "train")], tmp_path / "true")
        label([(corrupt_odometry(seq, scale=0.2), "train")], tmp_path / "scaled")
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("labels by")]
    assert lines[0].startswith("labels by csm-odom-prior (") and lines[1].startswith("labels by csm (wheel odometry")


def test_a_step_the_scans_do_not_confirm_is_dropped(seq):
    """With ``min_agreement_factor`` a consistent match is still dropped where the scans' points agree less than
    that share of the sequence's median under it: most beams of one scan read clutter close by (the covariance
    rule is left out here, so that only the agreement can drop it)."""
    bad = seq.ranges.copy()
    rng = np.random.default_rng(0)
    clutter = rng.random(bad.shape[1]) < 0.6
    bad[15, clutter] = rng.uniform(0.5, 1.5, clutter.sum())
    odd = dataclasses.replace(seq, ranges=bad)
    est = build_method("csm")
    plain = label_steps(est, odd, LabelRules(max_std_factor=np.inf))
    checked = label_steps(est, odd, LabelRules(max_std_factor=np.inf, min_agreement_factor=0.75))
    assert plain.counts()["unconfirmed"] == 0 and plain.kept[14:16].all()
    assert not checked.kept[14:16].any()  # both steps touching scan 15
    assert checked.counts()["unconfirmed"] == 2 and checked.kept.sum() == plain.kept.sum() - 2
