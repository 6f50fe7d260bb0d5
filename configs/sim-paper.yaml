# The first paper's scale: ~100,000 training pairs from 10 simulated
# trajectories (~10,000 scans each, ~17 minutes of driving at 10 Hz), 2 val
# and 3 test trajectories from worlds never used in training.
#   python -m data_tools.simulate --config configs/sim-paper.yaml --out data/sim-paper
seed: 0
dataset:
  name: simpaper
  description: "paper-scale simulated data set: 10 x 10,000 training scans; RPLidar A2 at 10 Hz"
  train: {trajectories: 10, scans: [9500, 10500]}
  val: {trajectories: 2, scans: [2000, 2000]}
  test: {trajectories: 3, scans: [3000, 3000]}
world:
  kinds: [apartment, office, warehouse, hall]
  people_share: 0.25
  people_count: [2, 5]
sensor:
  profile: rplidar-a2
robot:
  profile: default
