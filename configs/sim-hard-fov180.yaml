# Hard case: a 180 deg field of view. The RPLidar A2 cropped to the half
# circle ahead; the seed, world kinds and scan counts are those of
# configs/sim.yaml's test split, so these are the first three test
# trajectories of the default data set (same worlds, same motion; those
# three have no people there either) seen with half the field of view.
# Test split only.
#   python -m data_tools.simulate --config configs/sim-hard-fov180.yaml --out data/hard-fov180
seed: 0
dataset:
  name: hardfov180
  description: "hard case: 180 deg field of view (the sim test trajectories, cropped)"
  train: {trajectories: 0}
  val: {trajectories: 0}
  test: {trajectories: 3, scans: [400, 600]}
world:
  kinds: [apartment, office, warehouse, hall]
  people_share: 0.0
sensor:
  profile: rplidar-a2
  fov_deg: 180.0
