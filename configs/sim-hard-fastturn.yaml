# Hard case: fast turns. At almost every goal the robot spins on the spot by
# 270-720 deg at 1.5 rad/s (86 deg/s, ~8.6 deg per scan at 10 Hz), what
# users report losing scan matchers. Test split only.
#   python -m data_tools.simulate --config configs/sim-hard-fastturn.yaml --out data/hard-fastturn
seed: 1002
dataset:
  name: hardfastturn
  description: "hard case: spinning on the spot at 1.5 rad/s"
  train: {trajectories: 0}
  val: {trajectories: 0}
  test: {trajectories: 3, scans: [500, 600]}
world:
  kinds: [apartment, office, hall]
  people_share: 0.0
trajectory:
  spin_prob: 0.9
  spin_rate_dps: 86.0
  spin_angle_deg: [270.0, 720.0]
  turn_prob: 0.0
  pause_prob: 0.0
  min_goal_distance_m: 2.5
sensor:
  profile: rplidar-a2
