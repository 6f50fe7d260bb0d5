# The shipped network's second stage: configs/gridnet-universal.yaml's run, trained 4 more epochs on the
# same data at a lower peak learning rate (its validation error was still falling at the end of the first
# stage: 0.027, 0.018, 0.017 m over its last three epochs). Run after the first stage:
#   python -m gridodom.train --config configs/gridnet-universal-more.yaml
# then the third stage, configs/gridnet-universal-redraw.yaml, whose weights ship.
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
data:
  root: data/sim-universal  # random scanners; its val split (worlds of their own) validates
  build_default: false
  max_gap_frames: 3  # 10 Hz steps: the envelope where the network is accurate ...
  max_dist_m: 0.5
  max_angle_deg: 10.0
  weight: 1.0
  mix:
    - {root: data/sim-universal, weight: 0.5, max_gap_frames: 10, max_dist_m: 1.0, max_angle_deg: 30.0}  # ... and wider
    - {root: data/sim-sick, weight: 1.0}  # SICK 180 deg, 0.5 deg, 10 Hz
    - {root: data/sim-default, weight: 1.0}  # RPLidar-like 360 deg
    - {root: data/labels/freiburg-079-cut, weight: 1.0, splits: [train]}  # CSM labels of freiburg-079's first 60 %
train:
  name: gridnet-universal-more
  init_from: runs/gridnet-universal  # its best.pt: weights and target scaling
  epochs: 4
  pairs_per_epoch: 25000  # 100,000 more pairs (its training time: results/universal-network)
  lr: 0.0003
  warmup_steps: 100
