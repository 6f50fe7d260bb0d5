"""Scan and Sequence validation."""

import numpy as np
import pytest

from gridodom.errors import ValidationError
from gridodom.scan import Scan, SensorInfo, Sequence


def seq_args(n=3, b=4):
    return dict(name="s", ranges=np.ones((n, b)), angles=np.linspace(-1, 1, b), timestamps=np.arange(n) * 0.1)


def test_invalid_ranges_become_no_return():
    s = Scan(np.array([1.0, np.nan, np.inf, -1.0, 0.0, 0.01, 30.0, 29.9]), np.zeros(8),
             min_range_m=0.05, max_range_m=30.0)
    assert s.valid.tolist() == [True, False, False, False, False, False, False, True]
    assert s.points().shape == (2, 2)


def test_scan_points_by_hand():
    s = Scan(np.array([2.0, 1.0]), np.array([0.0, np.pi / 2]))
    np.testing.assert_allclose(s.points(), [[2.0, 0.0], [0.0, 1.0]], atol=1e-6)


def test_scan_shape_mismatch():
    with pytest.raises(ValidationError, match="Scan.angles"):
        Scan(np.ones(4), np.ones(3))


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(ranges=np.ones(5)), r"Sequence.ranges: expected shape \(N, B\)"),
        (dict(angles=np.ones((3, 5))), r"Sequence.angles: expected shape \(3, 4\)"),
        (dict(timestamps=np.arange(4)), r"Sequence.timestamps: expected shape \(3,\)"),
        (dict(timestamps=np.array([0.0, 0.2, 0.1])), "decreases at scan 2"),
        (dict(timestamps=np.array([0.0, np.nan, 0.1])), "non-finite value at scan 1"),
        (dict(poses=np.zeros((2, 3))), r"Sequence.poses: expected shape \(3, 3\)"),
        (dict(poses=np.array([[0, 0, 0], [0, 0, 0], [0, np.nan, 0.0]])), "non-finite pose at scan 2"),
        (dict(odometry=np.array([[0, 0, 0], [np.inf, 0, 0], [0, 0, 0.0]])), "odometry: non-finite pose at scan 1"),
        (dict(name="a/b"), "file name"),
        (dict(name=""), "non-empty"),
    ],
)
def test_sequence_validation(change, match):
    args = seq_args()
    args.update(change)
    with pytest.raises(ValidationError, match=match):
        Sequence(**args)


def test_sensor_validation():
    with pytest.raises(ValidationError, match="max_range_m"):
        SensorInfo(min_range_m=1.0, max_range_m=0.5)
    with pytest.raises(ValidationError, match="unknown keys"):
        SensorInfo.from_dict({"name": "x", "colour": "red"})


def test_from_scans_pads_and_scan_drops_padding():
    a = Scan(np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.1, 0.2]), timestamp=0.0)
    b = Scan(np.array([1.5, 2.5]), np.array([0.05, 0.15]), timestamp=0.1)
    seq = Sequence.from_scans("pad", [a, b], SensorInfo())
    assert seq.ranges.shape == (2, 3)
    assert np.isnan(seq.angles[1, 2]) and np.isnan(seq.ranges[1, 2])
    assert len(seq.scan(1).ranges) == 2
    with pytest.raises(IndexError, match="out of range"):
        seq.scan(2)


def test_path_length_and_subset():
    args = seq_args(4)
    args["poses"] = np.array([[0, 0, 0], [3, 4, 0], [3, 4, 1], [3, 5, 0.0]])
    seq = Sequence(**args)
    assert seq.path_length_m() == pytest.approx(6.0)
    sub = seq.subset(slice(0, 4, 2))
    assert len(sub) == 2 and sub.path_length_m() == pytest.approx(5.0)
