# The shipped coarse network (gridodom/weights/gridnet-coarse.pt, `--checkpoint pretrained-coarse`):
# the keyframe hybrid's proposer (gridodom odometry --method hybrid on a keyframe log; preset keyframe-coarse).
# gridnet-lite.yaml's data and input layout (15 m grid + 45 m context grid per scan) at half the resolution, 112 cells
# (0.134 m and 0.40 m a cell), on four convolutions of (8, 16, 32, 64) channels: about a sixteenth of the universal
# network's multiply-adds. Keyframe failures are wrong basins, not centimetres: the coarse network finds the basins,
# the hybrid's matcher gives the pose (results/cost/README.md). The data as at the top of gridnet-universal.yaml, then
#   python -m gridodom.train --config configs/gridnet-coarse-long.yaml   (times: results/cost/README.md)
#   python -m gridodom.export --checkpoint runs/gridnet-coarse-long --release gridodom/weights/gridnet-coarse.pt \
#       --passes 3 --keyframe-m 1.0 --keyframe-passes 2 --keyframe-fuse 4.0
# (gridnet-coarse.yaml trained three times as long: 900,000 pairs)
grid: {size_cells: 112, span_m: 15.0, robot_radius_m: 0.2}
model:
  name: gridnet
  encoder: grid-context
  encoder_args: {context_span_m: 45.0}
  args: {channels: [8, 16, 32, 64]}
data:
  root: data/sim-universal
  build_default: false
  max_gap_frames: 3
  max_dist_m: 0.5
  max_angle_deg: 10.0
  weight: 1.0
  mix:
    - {root: data/sim-universal, weight: 0.75, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
    - {root: data/sim-sick, weight: 0.75}
    - {root: data/sim-sick, weight: 0.5, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
    - {root: data/sim-default, weight: 0.5}
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train]}
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train], max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3
  redraw_deg: 12.0
train:
  name: gridnet-coarse-long
  epochs: 36
  pairs_per_epoch: 25000  # 900,000 pairs
  lr: 0.001
  warmup_steps: 300
  eval_test: false
