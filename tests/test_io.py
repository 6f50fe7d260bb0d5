"""On-disk sequence and dataset format: round trips, atomicity, rejection of bad files."""

import gzip
import json
import os

import numpy as np
import pytest

from gridodom import io
from gridodom.errors import DataFormatError, ValidationError
from tests.synthetic import make_sequence


@pytest.fixture(scope="module")
def seq():
    s = make_sequence(12, beams=90, seed=3)
    return io.Sequence(s.name, s.ranges, s.angles, s.timestamps, s.sensor, s.poses,
                       odometry=s.poses + 0.01, extra={"world": "room", "seed": 3})


def test_sequence_round_trip(tmp_path, seq):
    p = io.save_sequence(tmp_path / "a.npz", seq)
    back = io.load_sequence(p)
    np.testing.assert_array_equal(back.ranges, seq.ranges)
    np.testing.assert_array_equal(back.angles, seq.angles)
    np.testing.assert_array_equal(back.poses, seq.poses)
    np.testing.assert_array_equal(back.odometry, seq.odometry)
    assert back.sensor == seq.sensor and back.extra == seq.extra and back.name == seq.name


def test_bytes_are_deterministic(seq):
    assert io.sequence_to_bytes(seq) == io.sequence_to_bytes(seq)


def test_sequence_without_poses(tmp_path, seq):
    s = io.Sequence("nopose", seq.ranges, seq.angles, seq.timestamps, seq.sensor)
    back = io.load_sequence(io.save_sequence(tmp_path / "b.npz", s))
    assert back.poses is None and back.odometry is None


def test_truncated_file_rejected(tmp_path, seq):
    data = io.sequence_to_bytes(seq)
    p = tmp_path / "t.npz"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataFormatError, match="unreadable or truncated"):
        io.load_sequence(p)


def test_foreign_npz_rejected(tmp_path):
    p = tmp_path / "foreign.npz"
    np.savez(p, x=np.zeros(3))
    with pytest.raises(DataFormatError, match="not a gridodom-sequence file"):
        io.load_sequence(p)


def test_pickled_object_array_is_not_loaded(tmp_path):
    p = tmp_path / "evil.npz"
    np.savez(p, format=np.array("gridodom-sequence"), version=np.array(1),
             ranges=np.array([object()], dtype=object), angles=np.zeros(1), timestamps=np.zeros(1),
             meta=np.array("{}"))
    with pytest.raises(DataFormatError):
        io.load_sequence(p)


def test_other_files_rejected(tmp_path):
    p = tmp_path / "x.npz"
    p.write_bytes(gzip.compress(b"hello"))
    with pytest.raises(DataFormatError):
        io.load_sequence(p)
    with pytest.raises(DataFormatError, match="no such sequence file"):
        io.load_sequence(tmp_path / "missing.npz")


def test_future_version_rejected(tmp_path, seq):
    p = tmp_path / "v.npz"
    np.savez(p, format=np.array("gridodom-sequence"), version=np.array(99))
    with pytest.raises(DataFormatError, match="format version 99"):
        io.load_sequence(p)


def test_dataset_round_trip_and_hash_check(tmp_path, seq):
    s2 = make_sequence(8, beams=90, seed=4, name="other")
    ds = io.write_dataset(tmp_path / "ds", [(seq, "train"), (s2, "test")], "two sequences")
    back = io.load_dataset(tmp_path / "ds")
    assert back.names("train") == [seq.name] and back.names("test") == ["other"]
    assert back.names() == [seq.name, "other"]
    assert len(back.load("other")) == 8
    assert ds.entries == back.entries
    # a file changed behind the manifest's back is caught
    f = tmp_path / "ds" / "other.npz"
    f.write_bytes(io.sequence_to_bytes(make_sequence(8, beams=90, seed=5, name="other")))
    with pytest.raises(DataFormatError, match="does not match the manifest"):
        back.load("other")
    with pytest.raises(KeyError, match="no sequence named"):
        back.load("nope")
    with pytest.raises(ValidationError, match="unknown split"):
        back.names("training")


def test_dataset_rejects_bad_input(tmp_path, seq):
    with pytest.raises(ValidationError, match="split 'dev'"):
        io.write_dataset(tmp_path / "d1", [(seq, "dev")])
    with pytest.raises(ValidationError, match="duplicate"):
        io.write_dataset(tmp_path / "d2", [(seq, "train"), (seq, "test")])
    with pytest.raises(DataFormatError, match="no manifest.json"):
        io.load_dataset(tmp_path)
    (tmp_path / "d3").mkdir()
    (tmp_path / "d3" / "manifest.json").write_text("{not json")
    with pytest.raises(DataFormatError, match="not valid JSON"):
        io.load_dataset(tmp_path / "d3")
    (tmp_path / "d3" / "manifest.json").write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(DataFormatError, match="not a gridodom-dataset manifest"):
        io.load_dataset(tmp_path / "d3")


def test_atomic_write_leaves_old_file_on_failure(tmp_path, monkeypatch):
    p = tmp_path / "f.txt"
    io.atomic_write_text(p, "old")

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        io.atomic_write_text(p, "new")
    assert p.read_text() == "old"
    assert [x.name for x in tmp_path.iterdir()] == ["f.txt"]  # no temporary left behind


def test_written_files_are_readable_by_others(tmp_path):
    old = os.umask(0o022)
    try:
        p = io.atomic_write_text(tmp_path / "perm.txt", "x")
    finally:
        os.umask(old)
    assert p.stat().st_mode & 0o777 == 0o644
