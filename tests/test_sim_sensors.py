"""Sensor models: beam angles per scan and the measurement model."""

import dataclasses
import math

import numpy as np
import pytest

from data_tools.sim.config import load_sensor_profile
from data_tools.sim.sensors import beam_angles, observe, sensor_info


def test_rplidar_angles_change_from_scan_to_scan():
    prof = load_sensor_profile("rplidar-a2")
    a = beam_angles(prof, 50, np.random.default_rng(0))
    counts = np.isfinite(a).sum(1)
    # 4000 samples/s at 10 Hz +- 1 %: about 400 beams (+1 overlapping the start), count varies
    assert 390 <= counts.min() and counts.max() <= 412 and len(set(counts)) > 1
    assert not np.allclose(a[0, :300], a[1, :300])  # the first angle is random
    for row, n in zip(a, counts):
        v = row[:n]
        assert np.all(np.diff(v) >= 0) and v[0] >= -math.pi and v[-1] < math.pi
    spacing = np.diff(a[0, : counts[0]])
    assert np.median(spacing) == pytest.approx(math.radians(0.9), rel=0.03)


def test_fixed_angle_scanners():
    sick = load_sensor_profile("sick-lms200")
    a = beam_angles(sick, 3, np.random.default_rng(0))
    assert a.shape == (3, 181)
    np.testing.assert_allclose(a[0], np.radians(np.arange(-90, 91)), atol=1e-12)
    np.testing.assert_array_equal(a[0], a[2])  # the same every scan
    hok = load_sensor_profile("hokuyo-utm30lx")
    b = beam_angles(hok, 1, np.random.default_rng(0))
    assert b.shape == (1, 1081)
    assert b[0, 0] == pytest.approx(math.radians(-135)) and b[0, -1] == pytest.approx(math.radians(135))


def test_cropped_rplidar_keeps_the_front_half():
    prof = dataclasses.replace(load_sensor_profile("rplidar-a2"), fov_deg=180.0)
    a = beam_angles(prof, 20, np.random.default_rng(1))
    v = a[np.isfinite(a)]
    assert np.all(np.abs(v) <= math.pi / 2 + 1e-9)
    assert 195 <= np.isfinite(a).sum(1).min() <= 205


def test_observe_noise_dropouts_and_limits():
    prof = dataclasses.replace(load_sensor_profile("rplidar-a2"), dropout_prob=0.1, noise_sigma_m=0.01,
                               noise_sigma_per_m=0.01, grazing_dropout_deg=80.0)
    rng = np.random.default_rng(0)
    n = 200000
    true = np.full(n, 5.0)
    true[:10] = np.inf  # nothing hit
    true[10:20] = 0.05  # closer than min range 0.15
    cos = np.ones(n, np.float32)
    cos[20:30] = 0.1  # 84 deg incidence: grazing, lost
    r = observe(true, cos, prof, rng)
    assert r.dtype == np.float32
    assert np.all(np.isnan(r[:30]))
    body = r[30:]
    assert np.isnan(body).mean() == pytest.approx(0.1, abs=0.005)
    # std 0.01 + 0.01 * 5 m = 0.06 m
    assert np.nanstd(body) == pytest.approx(0.06, rel=0.03)
    assert np.nanmean(body) == pytest.approx(5.0, abs=0.002)
    # beyond the maximum range: no return
    assert np.isnan(observe(np.array([11.999, 12.5]), np.ones(2), dataclasses.replace(prof, noise_sigma_m=0,
                    noise_sigma_per_m=0, dropout_prob=0), rng)[1])


def test_sensor_info():
    info = sensor_info(load_sensor_profile("rplidar-a2"), "test config")
    assert info.name == "rplidar-a2" and info.max_range_m == 12.0 and info.min_range_m == 0.15
    assert info.fov_rad == pytest.approx(2 * math.pi) and info.rate_hz == 10.0
    assert info.licence == "simulated, CC0" and info.source == "test config"
