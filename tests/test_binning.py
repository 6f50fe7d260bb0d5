"""Angle binning of the second paper: hand cases, edges, Table 1 statistics, the table command."""

import math

import numpy as np
import pytest

from gridodom.binning import (
    array_density,
    bin_edges,
    bin_scan,
    bin_scans,
    binning_stats,
    collisions_per_frame,
    num_bins,
)
from gridodom.errors import ValidationError


def test_num_bins_and_rejected_betas():
    assert num_bins(1.0) == 360 and num_bins(0.1) == 3600 and num_bins(0.25) == 1440 and num_bins(0.5) == 720
    assert num_bins(0.9) == 400
    for bad in (0.7, 0.0, -1.0, float("nan"), 400.0):
        with pytest.raises(ValidationError, match="beta_deg"):
            num_bins(bad)
    with pytest.raises(ValidationError, match="does not divide 360"):
        bin_scan(np.ones(3), np.zeros(3), 0.7)
    edges = bin_edges(90.0)
    np.testing.assert_allclose(edges, [-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi])


def test_two_returns_in_one_bin_keep_the_smaller():
    # beta 90 deg: bins [-180, -90), [-90, 0), [0, 90), [90, 180)
    ranges = np.array([2.0, 1.5, 3.0, 4.0])
    angles = np.radians([10.0, 80.0, -100.0, 100.0])
    out = bin_scan(ranges, angles, 90.0)
    assert out.dtype == np.float32 and out.shape == (4,)
    np.testing.assert_array_equal(out, [3.0, 0.0, 1.5, 4.0])  # bin 1 empty -> 0
    assert collisions_per_frame(ranges, angles, 90.0) == 1  # 4 returns, 3 occupied bins
    assert array_density(ranges, angles, 90.0) == pytest.approx(0.75)


def test_edges_wrap_and_invalid_returns():
    # -180 deg is bin 0, +180 deg wraps to it too; 0 deg opens bin 2 (of 4)
    angles = np.array([-math.pi, math.pi, 0.0, 2 * math.pi + 0.1, np.nan, 0.5, 0.6])
    ranges = np.array([5.0, 4.0, 1.0, 2.0, 1.0, np.nan, -1.0])  # NaN angle, NaN range, negative: no return
    out = bin_scan(ranges, angles, 90.0)
    np.testing.assert_array_equal(out, [4.0, 0.0, 1.0, 0.0])  # 2 pi + 0.1 wraps into bin 2: min(1, 2)
    st = binning_stats(ranges, angles, 90.0)
    assert st.returns[0] == 4 and st.occupied[0] == 2 and st.collisions[0] == 2
    # an angle a hair below pi lands in the last bin, not past it
    assert bin_scan([1.0], [math.pi - 1e-15], 1.0)[-1] == 1.0


def test_empty_bins_are_zero_and_half_scanner_leaves_half_empty():
    # a 180 deg scanner, 1 deg apart, centred ahead: beams at -89.5, -88.5, ..., 89.5 deg
    angles = np.radians(np.arange(-89.5, 90.0, 1.0))
    ranges = np.full(len(angles), 3.0)
    out = bin_scan(ranges, angles, 1.0)
    assert len(angles) == 180 and np.all((out == 0) | (out == 3.0))
    # bins 90 .. 269 cover [-90, 90): all full; the back half, bins 0-89 and 270-359, empty
    assert (out > 0).sum() == 180 and array_density(ranges, angles, 1.0) == pytest.approx(0.5)
    assert np.all(out[90:270] == 3.0)
    assert np.all(out[:90] == 0) and np.all(out[270:] == 0)
    assert bin_scan(np.full(3, np.nan), np.zeros(3), 1.0).sum() == 0


def test_batched_matches_single_and_shared_angles():
    rng = np.random.default_rng(0)
    ranges = rng.uniform(0.2, 10, (5, 400))
    ranges[ranges > 9] = np.nan
    angles = rng.uniform(-np.pi, np.pi, (5, 400))
    out = bin_scans(ranges, angles, 0.5)
    assert out.shape == (5, 720) and out.dtype == np.float32
    for i in range(5):
        np.testing.assert_array_equal(out[i], bin_scan(ranges[i], angles[i], 0.5))
    shared = bin_scans(ranges, angles[0], 0.5)  # one angle table for all scans
    np.testing.assert_array_equal(shared[0], out[0])
    c = collisions_per_frame(ranges, angles, 0.5)
    d = array_density(ranges, angles, 0.5)
    assert c.shape == d.shape == (5,)
    np.testing.assert_array_equal(c, np.isfinite(ranges).sum(1) - (out > 0).sum(1))
    with pytest.raises(ValidationError, match="angles"):
        bin_scans(ranges, angles[:, :10], 0.5)
    with pytest.raises(ValidationError, match="bin_scans"):
        bin_scan(ranges, angles, 0.5)


def test_table1_command_smoke(tmp_path):
    from data_tools import table1

    out = tmp_path / "t1.md"
    args = ["--out", str(out), "--betas", "0.5", "1.0", "--set", "dataset.test.trajectories=1",
            "--set", "dataset.test.scans=[20, 20]"]
    assert table1.main(args) == 0
    text = out.read_text()
    assert "python -m data_tools.table1" in text and "| 1 | 360 | 2.54 | 89 % |" in text
    assert "| 0.5 | 720 | 0.48 | 46 % |" in text
    with pytest.raises(ValidationError):
        table1.main(["--out", str(out), "--betas", "0.7"])
