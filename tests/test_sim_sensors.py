"""Sensor models: beam angles per scan and the measurement model."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from data_tools.sim.config import (
    NO_RETURN,
    SensorRandomConfig,
    SimConfig,
    load_sensor_profile,
    resolve,
)
from data_tools.sim.dataset import plan_dataset, simulate_sequence
from data_tools.sim.raycast import build_scene, cast
from data_tools.sim.sensors import beam_angles, draw_sensor, no_return_value, observe, sensor_info
from gridodom.config import load_config
from gridodom.encoders import GridEncoder
from gridodom.errors import ConfigError
from gridodom.io import load_sequence, save_sequence
from gridodom.scan import Scan, SensorInfo, Sequence

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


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


def _wrap_deg(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


@pytest.mark.parametrize("rotating", [False, True])
def test_field_of_view_centred_off_ahead(rotating):
    # 200 deg centred at 150 deg: from 50 deg round through +-180 to -110 deg
    base = load_sensor_profile("rplidar-a2" if rotating else "sick-lms200")
    prof = dataclasses.replace(base, fov_deg=200.0, fov_centre_deg=150.0,
                               **({} if rotating else {"angular_step_deg": 1.0}))
    a = beam_angles(prof, 10, np.random.default_rng(0))
    counts = np.isfinite(a).sum(1)
    deg = np.degrees(a[np.isfinite(a)])
    assert np.all((deg >= -180.0) & (deg < 180.0))
    assert np.all(np.abs(_wrap_deg(deg - 150.0)) <= 100.0 + 1e-6)
    # the beams fill the field of view: both of its ends and the back of the robot
    assert np.abs(_wrap_deg(deg - 50.0)).min() < 1.0 and np.abs(_wrap_deg(deg + 110.0)).min() < 1.0
    assert np.abs(_wrap_deg(deg - 180.0)).min() < 1.0 and np.all(np.abs(deg) > 49.0)
    if rotating:  # 0.9 deg apart: about 222 beams
        assert 215 <= counts.min() and counts.max() <= 230
    else:
        assert np.all(counts == 201)


def test_draw_sensor_follows_the_configured_ranges():
    base = load_sensor_profile("rplidar-a2")
    cfg = SensorRandomConfig(enabled=True)
    drawn = [draw_sensor(base, cfg, np.random.default_rng(k)) for k in range(400)]
    assert draw_sensor(base, cfg, np.random.default_rng(7)) == drawn[7]  # the seed decides
    fov = np.array([p.fov_deg for p in drawn])
    centre = np.array([p.fov_centre_deg for p in drawn])
    beams = np.array([p.nominal_beams for p in drawn])
    max_r = np.array([p.max_range_m for p in drawn])
    assert 180 <= fov.min() and fov.max() <= 360 and np.median(fov) == pytest.approx(270, abs=15)
    assert -180 <= centre.min() < -150 and 150 < centre.max() <= 180
    # log-uniform: the median is the geometric mean of the bounds (600 beams, 20 m)
    assert 178 <= beams.min() and beams.max() <= 2002
    assert np.median(beams) == pytest.approx(math.sqrt(180 * 2000), rel=0.15)
    assert 5 <= max_r.min() and max_r.max() <= 80 and np.median(max_r) == pytest.approx(20, rel=0.15)
    assert all(0.005 <= p.noise_sigma_m <= 0.03 and p.noise_sigma_per_m == 0 for p in drawn)
    assert all(0 <= p.dropout_prob <= 0.05 for p in drawn)
    assert {p.no_return for p in drawn} == set(NO_RETURN)
    rot = [p for p in drawn if p.samples_per_s is not None]
    assert 150 < len(rot) < 250 and all(p.random_phase for p in rot)
    # kept from the profile
    assert all(p.rate_hz == 10.0 and p.min_range_m == 0.15 and p.grazing_dropout_deg == 85.0 for p in drawn)
    # the beams a scan actually has match the drawn count
    for p in drawn[:20]:
        n = np.isfinite(beam_angles(p, 3, np.random.default_rng(0))).sum(1)
        assert np.all(np.abs(n - p.nominal_beams) <= max(3, 0.02 * p.nominal_beams))


def test_randomise_config_is_checked():
    with pytest.raises(ConfigError, match="sensor.randomise.fov_deg"):
        SensorRandomConfig(fov_deg=(180.0, 400.0))
    with pytest.raises(ConfigError, match="sensor.randomise.no_return"):
        SensorRandomConfig(no_return=["nan", "minus-one"])
    with pytest.raises(ConfigError, match="sensor.randomise.beams"):
        SensorRandomConfig(beams=(1, 10))
    with pytest.raises(ConfigError, match="sensor.randomise.max_range_m.*no usable range"):
        resolve(load_config(SimConfig, None, ["sensor.randomise.enabled=true",
                                              "sensor.randomise.max_range_m=[0.2, 1.0]"]))


def test_observe_reports_lost_beams_in_each_convention():
    prof = dataclasses.replace(load_sensor_profile("rplidar-a2"), dropout_prob=0.3)
    true = np.r_[np.full(1000, 4.0), np.inf, 20.0, 0.05, np.nan]  # hits, nothing, too far, too near, no beam
    cos = np.ones(len(true), np.float32)
    out = {c: observe(true, cos, dataclasses.replace(prof, no_return=c), np.random.default_rng(3)) for c in NO_RETURN}
    lost = np.isnan(out["nan"])
    assert 250 < lost[:1000].sum() < 350 and lost[1000:1003].all()
    for c, r in out.items():
        value = no_return_value(dataclasses.replace(prof, no_return=c))
        np.testing.assert_array_equal(r[~lost], out["nan"][~lost])  # the same returns
        assert np.isnan(r[-1])  # a missing beam is padding, not a lost return
        if c != "nan":
            np.testing.assert_array_equal(r[lost[:-1].nonzero()], np.float32(value))
    assert no_return_value(dataclasses.replace(prof, no_return="max_range")) == 12.0


def test_no_return_conventions_give_the_same_grid(tmp_path):
    # a scan of a 6 m x 4 m room with an open side (beams out of it return nothing) and lost beams
    room = np.array([[-3, -2, 3, -2], [3, -2, 3, 2], [3, 2, -3, 2]], float)
    prof = dataclasses.replace(load_sensor_profile("rplidar-a2"), max_range_m=6.0, dropout_prob=0.1)
    angles = beam_angles(prof, 2, np.random.default_rng(0))
    poses = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.05]])
    true, cos = cast(build_scene(room), poses, angles, prof.max_range_m)
    enc = GridEncoder()
    grids, raws = {}, {}
    for c in NO_RETURN:
        p = dataclasses.replace(prof, no_return=c)
        raws[c] = observe(true, cos, p, np.random.default_rng(1))
        info = SensorInfo(c, 2 * math.pi, p.min_range_m, p.max_range_m)
        seq = Sequence(f"room-{c}", raws[c], angles.astype(np.float32), np.arange(2) / 10.0, info, poses)
        seq = load_sequence(save_sequence(tmp_path / f"{c}.npz", seq))  # what a data set holds and reads
        grids[c] = enc.encode(seq.ranges[:1], seq.angles[:1], seq.ranges[1:], seq.angles[1:])
        scan = Scan(raws[c][0], angles[0], p.min_range_m, p.max_range_m)
        np.testing.assert_array_equal(scan.points(), Scan(raws["nan"][0], angles[0], 0.15, 6.0).points())
    assert (raws["zero"] == 0).sum() > 50 and (raws["max_range"] == np.float32(6.0)).sum() > 50
    assert np.isinf(raws["inf"]).sum() > 50
    assert grids["nan"].sum() > 1000 and grids["nan"][0, 0, 112, 112] == 0  # walls, nothing at the robot
    for c in NO_RETURN:
        np.testing.assert_array_equal(grids[c], grids["nan"])


def _tiny(*extra):
    return resolve(load_config(SimConfig, None, [
        "dataset.train.trajectories=2", "dataset.val.trajectories=0", "dataset.test.trajectories=0",
        "dataset.train.scans=[20, 20]", "world.kinds=[hall, building]", *extra]))


def test_randomised_sequences_record_their_sensor():
    on, off = _tiny("sensor.randomise.enabled=true"), _tiny()
    for job in plan_dataset(on):
        seq = simulate_sequence(on, job).sequence
        plain = simulate_sequence(off, job).sequence
        drawn = seq.extra["sensor_profile"]
        assert "sensor_profile" not in plain.extra
        assert seq.sensor.name == drawn["name"] and seq.sensor.name.startswith("random-")
        assert seq.sensor.max_range_m == drawn["max_range_m"] != plain.sensor.max_range_m
        assert seq.sensor.fov_rad == pytest.approx(math.radians(drawn["fov_deg"]))
        half = math.radians(drawn["fov_deg"]) / 2 + 1e-5
        off_centre = np.abs(np.angle(np.exp(1j * (seq.angles[np.isfinite(seq.angles)]
                                                    - math.radians(drawn["fov_centre_deg"])))))
        assert off_centre.max() <= half
        assert np.nanmax(seq.ranges) < drawn["max_range_m"]
        # the scanner has a stream of its own: world and trajectory are those of the plain run
        np.testing.assert_array_equal(seq.poses, plain.poses)
        np.testing.assert_array_equal(simulate_sequence(on, job).sequence.ranges, seq.ranges)


def test_universal_config():
    res = resolve(load_config(SimConfig, CONFIGS / "sim-universal.yaml"))
    cfg = res.cfg
    assert cfg.sensor.randomise.enabled and res.sensor.rate_hz == 10.0
    assert cfg.trajectory.max_speed_mps == 1.5 and cfg.trajectory.max_yaw_rate_dps == 120.0
    jobs = plan_dataset(res)
    assert [sum(j.split == s for j in jobs) for s in ("train", "val", "test")] == [30, 4, 4]
    assert {j.kind for j in jobs} == {"building", "apartment", "office", "warehouse", "hall", "corridor"}
    assert sum(j.kind == "building" for j in jobs) / len(jobs) == pytest.approx(0.5, abs=0.05)
    assert len({j.world_seed for j in jobs}) == len(jobs)  # a world per trajectory: no split shares one


def test_long_corridors_config():
    res = resolve(load_config(SimConfig, CONFIGS / "sim-long-corridors.yaml"))
    cfg = res.cfg
    assert cfg.world.kinds == ["building"] and cfg.world.building.perimeter_m[0] >= 120.0
    assert cfg.world.building.open_door_prob <= 0.1 and cfg.world.building.clutter_per_10m[1] <= 0.5
    assert cfg.sensor.randomise.enabled and cfg.sensor.randomise.max_range_m[0] >= 20.0
    jobs = plan_dataset(res)
    assert [sum(j.split == s for j in jobs) for s in ("train", "val", "test")] == [16, 5, 5]
    assert len({j.world_seed for j in jobs}) == len(jobs)
    # the first test trajectory, cut short: a long-range scanner sees down the corridor, beyond the 15 m grid
    short = resolve(load_config(SimConfig, CONFIGS / "sim-long-corridors.yaml", ["dataset.test.scans=[40,41]"]))
    seq = simulate_sequence(short, next(j for j in plan_dataset(short) if j.split == "test")).sequence
    assert 40 <= seq.ranges.shape[0] <= 41 and np.nanmax(np.where(np.isinf(seq.ranges), np.nan, seq.ranges)) > 7.5
