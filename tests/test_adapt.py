"""gridodom adapt: labels from the scans alone, the held-out part, and what it refuses."""

import dataclasses
import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from data_tools.readers import read_input
from gridodom.checkpoint import load_checkpoint
from gridodom.commands import adapt as adapt_cmd
from gridodom.commands import train as train_cmd
from gridodom.commands.adapt import MIN_PAIRS, adapt, split_holdout
from gridodom.errors import ConfigError, DataFormatError
from gridodom.interrupt import Interrupted
from gridodom.odometer import NetworkEstimator
from gridodom.presets import network_preset
from gridodom.search import SearchOptions

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "aces-corrected.log.gz"


def _same_weights(a: dict, b: dict) -> bool:
    sa, sb = a["state_dict"], b["state_dict"]
    return sa.keys() == sb.keys() and all(np.array_equal(v.numpy(), sb[k].numpy()) for k, v in sa.items())


@pytest.fixture(scope="module")
def aces_head():
    """The sample log's first 200 scans (a keyframe log with wheel odometry and reference poses)."""
    (seq,) = read_input(SAMPLE)
    return seq.subset(np.arange(200))


def test_split_holdout_drops_the_poses_of_the_part_adapted_on(aces_head):
    first, rest = split_holdout([aces_head], 0.3)
    assert len(first[0]) == 140 and len(rest[0]) == 60
    assert first[0].poses is None and rest[0].poses is not None
    assert first[0].odometry is not None  # wheel odometry is not a reference: the labeller may use it
    np.testing.assert_array_equal(rest[0].ranges[0], aces_head.ranges[140])
    whole, none = split_holdout([aces_head], 0.0)
    assert len(whole[0]) == 200 and none == []


def test_a_log_too_short_says_how_many_scans_it_needs(aces_head):
    with pytest.raises(DataFormatError, match=f"at least {MIN_PAIRS} consecutive pairs.*at least 145 scans"):
        split_holdout([aces_head.subset(np.arange(120))], 0.3)
    with pytest.raises(ConfigError, match="--holdout"):
        split_holdout([aces_head], 1.0)


def test_labels_mostly_unsure_write_no_checkpoint(aces_head, tmp_path):
    rng = np.random.default_rng(0)
    order = rng.permutation(len(aces_head))  # the scans shuffled: consecutive ones are far apart
    shuffled = dataclasses.replace(aces_head, ranges=aces_head.ranges[order], odometry=None)
    with pytest.raises(DataFormatError, match="sure of .* adapting needs at least 50 %.*No checkpoint written"):
        adapt([shuffled], tmp_path / "out", holdout=0.0, train_pairs=64)
    assert not (tmp_path / "out" / "best.pt").exists()


def test_a_budget_too_small_for_one_pass_over_the_labels(aces_head, tiny_data, tmp_path, monkeypatch):
    monkeypatch.setattr(adapt_cmd, "_probe_rate", lambda cfg, probe_dir: 50.0)
    with pytest.raises(ConfigError, match=r"one pass over the \d+ labels .* needs --minutes \d+ or more"):
        adapt([aces_head], tmp_path / "out", minutes=0.4, holdout=0.0, sim_root=tiny_data)
    assert not (tmp_path / "out" / "best.pt").exists()


@pytest.mark.slow
def test_reference_poses_are_never_read(aces_head, tiny_data, tmp_path):
    """Garbage in place of the reference poses gives the same labels and the same weights, bit for bit."""
    rng = np.random.default_rng(1)
    garbage = dataclasses.replace(aces_head, poses=rng.uniform(-1e3, 1e3, aces_head.poses.shape))
    kw = dict(holdout=0.0, train_pairs=128, sim_root=tiny_data, threads=1, progress=False, adapt_proposer=True)
    a = adapt([aces_head], tmp_path / "a", **kw)
    b = adapt([garbage], tmp_path / "b", **kw)
    assert a.label_pairs == b.label_pairs >= MIN_PAIRS and a.label_counts == b.label_counts
    ca, cb = load_checkpoint(a.checkpoint), load_checkpoint(b.checkpoint)
    assert _same_weights(ca, cb)
    shipped = load_checkpoint("pretrained")
    assert not _same_weights(ca, shipped)  # it did train
    # the shipped search settings and calibration travel with the adapted weights
    assert SearchOptions.from_dict(ca["inference"]) == SearchOptions.from_dict(shipped["inference"])
    assert ca["calibration"] == shipped["calibration"]
    # asked to, the coarse proposer that the keyframe search runs first is adapted alike, and the network names it
    assert ca["proposers"] == {"pretrained-coarse": "proposer.pt"} and a.proposer == a.checkpoint.parent / "proposer.pt"
    pa, pb = load_checkpoint(a.proposer), load_checkpoint(b.proposer)
    assert _same_weights(pa, pb) and not _same_weights(pa, load_checkpoint("pretrained-coarse"))
    assert NetworkEstimator.from_checkpoint(a.checkpoint, **network_preset("keyframe-search")).search.proposer == \
        str(a.proposer)


@pytest.mark.slow
def test_holdout_table_and_a_second_run_goes_on_from_the_first(aces_head, tiny_data, tmp_path):
    seq = aces_head.subset(np.arange(170))
    kw = dict(holdout=0.3, train_pairs=64, sim_root=tiny_data, threads=1, progress=False)
    res = adapt([seq], tmp_path / "out", **kw)
    rows = res.holdout_rows
    assert res.proposer is None and not load_checkpoint(res.checkpoint).get("proposers")  # by default the network alone
    assert [r["method"] for r in rows][:3] == ["shipped", "adapted", "matcher"]
    assert rows[2]["estimator"] == "csm-wide"  # a keyframe log: the wide scans-only matcher
    assert rows[0]["passes_per_pair"] == pytest.approx(rows[1]["passes_per_pair"], rel=0.1)
    assert [r["steps"] for r in rows] == [50] * len(rows), [r["steps"] for r in rows]
    head = (tmp_path / "out" / "holdout.csv").read_text().splitlines()[0].split(",")
    assert head[:3] == ["method", "steps", "rms_trans_m"] and "passes_per_pair" in head
    record = json.loads((tmp_path / "out" / "adapt.json").read_text())
    assert record["label_pairs"] == res.label_pairs and record["train_pairs"] == 64
    again = adapt([seq], tmp_path / "out", **kw)  # labels and training kept: the same checkpoint
    assert _same_weights(load_checkpoint(again.checkpoint), load_checkpoint(res.checkpoint))
    with pytest.raises(ConfigError, match="other settings"):
        adapt([seq], tmp_path / "out", **{**kw, "train_pairs": 128})


@pytest.mark.slow
def test_a_stopped_adapt_goes_on_to_the_weights_of_an_unstopped_one(aces_head, tiny_data, tmp_path, monkeypatch):
    kw = dict(holdout=0.0, train_pairs=192, sim_root=tiny_data, threads=1, progress=False)  # 3 steps
    whole = adapt([aces_head], tmp_path / "whole", **kw)
    step = train_cmd._Trainer.train_step

    def sigterm_after_the_first(self, *a, **k):
        step(self, *a, **k)
        if self.state.step == 1:
            os.kill(os.getpid(), signal.SIGTERM)
    monkeypatch.setattr(train_cmd._Trainer, "train_step", sigterm_after_the_first)
    with pytest.raises(Interrupted, match="same gridodom adapt command again"):
        adapt([aces_head], tmp_path / "cut", **kw)
    assert (tmp_path / "cut" / "run" / "last.pt").is_file() and not (tmp_path / "cut" / "best.pt").exists()
    assert load_checkpoint(tmp_path / "cut" / "run" / "last.pt")["step"] == 1
    monkeypatch.undo()
    again = adapt([aces_head], tmp_path / "cut", **kw)
    assert _same_weights(load_checkpoint(again.checkpoint), load_checkpoint(whole.checkpoint))


def test_a_network_adapted_again_keeps_the_proposer_it_was_adapted_with(tmp_path):
    from gridodom.checkpoint import release_checkpoint
    from gridodom.errors import CheckpointError
    from tests.test_odometer import tiny_checkpoint
    before = tmp_path / "before"
    before.mkdir()
    tiny_checkpoint(tmp_path / "tiny.pt")
    release_checkpoint(tmp_path / "tiny.pt", before / "proposer.pt")
    release_checkpoint(tmp_path / "tiny.pt", before / "best.pt", proposers={"pretrained-coarse": "proposer.pt"})
    again = tmp_path / "again"
    again.mkdir()
    assert adapt_cmd._kept_proposers(load_checkpoint(before), again) == {"pretrained-coarse": "proposer.pt"}
    assert (again / "proposer.pt").read_bytes() == (before / "proposer.pt").read_bytes()
    (before / "proposer.pt").unlink()
    with pytest.raises(CheckpointError, match="names proposer.pt, which is not beside it"):
        adapt_cmd._kept_proposers(load_checkpoint(before), tmp_path / "third")
