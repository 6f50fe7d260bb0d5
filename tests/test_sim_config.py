"""Simulator configs: the YAML files load, profiles resolve, invalid configs fail clearly."""

from pathlib import Path

import pytest

from data_tools.sim.config import (
    SimConfig,
    load_robot_profile,
    load_sensor_profile,
    resolve,
    robot_profiles,
    sensor_profiles,
)
from gridodom.config import load_config
from gridodom.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _res(*overrides, path=None):
    return resolve(load_config(SimConfig, path, list(overrides)))


@pytest.mark.parametrize("name", ["sim", "sim-paper", "sim-hard-corridor", "sim-hard-fastturn",
                                  "sim-hard-people", "sim-hard-fov180"])
def test_shipped_configs_resolve(name):
    res = _res(path=CONFIGS / f"{name}.yaml")
    assert res.sensor.name == "rplidar-a2"
    assert res.robot.radius_m == 0.2
    if name.startswith("sim-hard"):  # hard cases are test sets only
        assert res.cfg.dataset.train.trajectories == res.cfg.dataset.val.trajectories == 0
        assert res.cfg.dataset.test.trajectories >= 2


def test_profiles_and_beam_counts():
    assert {"rplidar-a2", "sick-lms200", "hokuyo-utm30lx"} <= set(sensor_profiles())
    assert "default" in robot_profiles()
    rp = load_sensor_profile("rplidar-a2")
    # 4000 samples/s at 10 Hz: 400 beams 0.9 deg apart
    assert rp.nominal_beams == 400 and rp.nominal_step_deg == pytest.approx(0.9)
    assert load_sensor_profile("sick-lms200").nominal_beams == 181  # 180 deg / 1 deg, both ends
    assert load_sensor_profile("hokuyo-utm30lx").nominal_beams == 1081  # 270 / 0.25 + 1
    assert load_robot_profile("default").radius_m == 0.2
    # overrides: the 0.5 deg SICK, a cropped RPLidar, a faster turn (fewer samples per turn)
    assert _res("sensor.profile=sick-lms200", "sensor.angular_step_deg=0.5").sensor.nominal_beams == 361
    assert _res("sensor.fov_deg=180").sensor.fov_deg == 180
    assert _res("sensor.rate_hz=12").sensor.nominal_beams == 333


def test_negative_range_rejected():
    with pytest.raises(ConfigError, match="max_range_m"):
        _res("sensor.max_range_m=-1")
    with pytest.raises(ConfigError, match="min_range_m"):
        _res("sensor.min_range_m=-0.1")


def test_unknown_profile_rejected_with_known_list():
    with pytest.raises(ConfigError, match=r"unknown sensor profile 'velodyne'.*rplidar-a2"):
        _res("sensor.profile=velodyne")
    with pytest.raises(ConfigError, match="unknown robot profile"):
        _res("robot.profile=tank")


def test_world_smaller_than_robot_rejected():
    # a 0.4 m corridor for a 0.4 m wide robot
    with pytest.raises(ConfigError, match="world.corridor.width_m.*too narrow"):
        _res("world.kinds=[corridor]", "world.corridor.width_m=[0.4, 0.5]")
    # a robot of 1 m radius does not pass the apartment doors
    with pytest.raises(ConfigError, match="door_width_m"):
        _res("robot.radius_m=1.0")
    # a hall of 1 m
    with pytest.raises(ConfigError, match="world.hall.size_m.*smaller than the robot"):
        _res("world.kinds=[hall]", "world.hall.size_m=[1.0, 1.0]")


def test_bad_values_and_keys_rejected():
    with pytest.raises(ConfigError, match="unknown kind"):
        _res("world.kinds=[castle]")
    with pytest.raises(ConfigError, match="no key 'speed'"):
        _res("trajectory.speed=3")
    with pytest.raises(ConfigError, match="expected a number"):
        _res("trajectory.max_speed_mps=fast")
    with pytest.raises(ConfigError, match=r"max_speed_mps \(0.1\) < min_speed_mps"):
        _res("trajectory.max_speed_mps=0.1")
    with pytest.raises(ConfigError, match="people_share"):
        _res("world.people_share=1.5")
    with pytest.raises(ConfigError, match=r"dataset.test.scans.*low <= high"):
        _res("dataset.test.scans=[50, 10]")
    with pytest.raises(ConfigError, match=r"expected \[low, high\]"):
        _res("world.people_count=[1, 2, 3]")
    with pytest.raises(ConfigError, match="wider than the profile"):
        _res("sensor.profile=sick-lms200", "sensor.fov_deg=270")
    with pytest.raises(ConfigError, match="spin_rate_dps"):
        _res("trajectory.spin_prob=0.5", "trajectory.spin_rate_dps=120")
