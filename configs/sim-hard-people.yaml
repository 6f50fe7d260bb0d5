# Hard case: 6-10 people walking through every world (circles of 0.18-0.25 m
# at lidar height, 0.5-1.3 m/s), so consecutive scans disagree. Test split only.
#   python -m data_tools.simulate --config configs/sim-hard-people.yaml --out data/hard-people
seed: 1003
dataset:
  name: hardpeople
  description: "hard case: people walking through the scene"
  train: {trajectories: 0}
  val: {trajectories: 0}
  test: {trajectories: 3, scans: [500, 600]}
world:
  kinds: [apartment, office, hall]
  people_share: 1.0
  people_count: [6, 10]
sensor:
  profile: rplidar-a2
