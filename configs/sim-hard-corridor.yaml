# Hard case: a long featureless corridor (40-60 m, ~2 m wide, nothing on the
# walls). Along the corridor the scans barely change: the degenerate case of
# scan matching. Test split only.
#   python -m data_tools.simulate --config configs/sim-hard-corridor.yaml --out data/hard-corridor
seed: 1001
dataset:
  name: hardcorridor
  description: "hard case: long featureless corridor"
  train: {trajectories: 0}
  val: {trajectories: 0}
  test: {trajectories: 3, scans: [500, 600]}
world:
  kinds: [corridor]
  people_share: 0.0
trajectory:
  min_goal_distance_m: 10.0   # drive along the corridor, not to and fro
  turn_prob: 0.1
sensor:
  profile: rplidar-a2
