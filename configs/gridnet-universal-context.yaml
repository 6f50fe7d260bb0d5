# The shipped network's fourth stage (gridodom/weights/gridnet-universal.pt since 2026-12-17 18:00, issue #12): the
# third stage (configs/gridnet-universal-redraw.yaml) given a second, coarser pair of grids over 45 m
# (gridodom.encoders.GridContextEncoder, "grid-context"), its first layer widened by zero weights (train.init_widen:
# it starts out computing exactly what the third stage did), fine-tuned on the third stage's data. On keyframe logs
# many steps are ~1 m along corridors whose doors and far end lie beyond the 15 m grid. No reference pose of a real
# log, nothing of intel, aces or freiburg-079's last 30 %. After the three stages before it (their commands:
# configs/gridnet-universal-redraw.yaml; time and figures: results/universal-network):
#   python -m gridodom.train --config configs/gridnet-universal-context.yaml
#   python -m gridodom.export --checkpoint runs/gridnet-universal-context --release gridodom/weights/gridnet-universal.pt \
#       --passes 1 --keyframe-m 1.0 --keyframe-passes 1 --keyframe-fuse 4.0 --proposer pretrained-coarse \
#       --proposer-passes 2 --proposer-keyframe-passes 2
#   (since 2026-12-25: the shipped coarse network runs each pair's first 2 passes and each keyframe match's
#   first 2, this one 1 of each; until then 3 passes and keyframe matches of 2, no proposer: results/cost)
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
model:
  encoder: grid-context
  encoder_args: {context_span_m: 45.0}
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
  name: gridnet-universal-context
  init_from: runs/gridnet-universal-redraw
  init_widen: true
  epochs: 5
  pairs_per_epoch: 25000
  lr: 0.0003
  warmup_steps: 100
