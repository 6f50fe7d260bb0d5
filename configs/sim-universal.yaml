# A simulated data set for training one network for real robots (issue #12).
# Every kind of world, about half the trajectories in "building" worlds (corridor
# loops with rooms, clutter and glass), and a scanner drawn per trajectory
# (sensor.randomise: field of view 180-360 deg pointing anywhere, 180-2000 beams,
# 5-80 m, 5-30 mm noise, 0-5 % dropout, rotating or fixed angles, lost beams read
# as NaN, 0, the maximum range or inf). 10 Hz; speeds as configs/sim.yaml but up
# to 1.5 m/s and 120 deg/s, so steps reach 0.15 m and 12 deg per scan (beyond the
# 10 deg of the first paper's pairs). 30 training trajectories of 400-600 scans,
# 4 val and 4 test, each in a world of its own (the splits share no world):
#   python -m data_tools.simulate --config configs/sim-universal.yaml --out data/sim-universal
seed: 0
dataset:
  name: universal
  description: "universal simulated data set: all world kinds (half buildings), a random scanner per trajectory, 10 Hz, up to 1.5 m/s and 120 deg/s"
  train: {trajectories: 30, scans: [400, 600]}
  val: {trajectories: 4, scans: [400, 600]}
  test: {trajectories: 4, scans: [400, 600]}
world:
  # kinds are cycled over the worlds of a split: every other one is a building
  kinds: [building, apartment, building, office, building, warehouse, building, hall, building, corridor]
  people_share: 0.25          # a quarter of the worlds of each split have people walking
  people_count: [2, 5]
  glass_return_deg: 5.0       # glass returns only beams within 5 deg of its normal
trajectory:
  min_speed_mps: 0.2
  max_speed_mps: 1.5
  max_yaw_rate_dps: 120.0
  max_accel_mps2: 0.8
  max_yaw_accel_dps2: 240.0
sensor:
  profile: rplidar-a2         # keeps its rate (10 Hz), 0.15 m minimum range and 85 deg grazing limit
  rate_hz: 10.0
  randomise:
    enabled: true
    fov_deg: [180.0, 360.0]
    fov_centre_deg: [-180.0, 180.0]
    beams: [180, 2000]
    max_range_m: [5.0, 80.0]
    noise_sigma_m: [0.005, 0.03]
    dropout_prob: [0.0, 0.05]
    rotating_share: 0.5
    no_return: ["nan", "zero", "max_range", "inf"]
robot:
  profile: default
