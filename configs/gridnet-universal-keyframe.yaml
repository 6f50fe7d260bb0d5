# Experiment (issue #12), not shipped: the shipped network (fourth stage, configs/gridnet-universal-context.yaml)
# fine-tuned on real keyframe pairs too: intel's CSM labels (python -m gridodom.label data/carmen/intel --out
# data/labels/intel --to-split train; made from its scans and wheel odometry, no reference pose). On aces the
# network alone fails mostly on ~1 m steps along corridors whose cues lie inside the 45 m context grid but outside
# the 15 m one: the input holds the answer, the network does not read it (figures: results/universal-network,
# "Analysis: what aces's corridor steps need"). aces stays out of training, so its figures stay held out; intel's
# are not.
#   python -m gridodom.train --config configs/gridnet-universal-keyframe.yaml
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
    - {root: data/labels/intel, weight: 0.75, splits: [train], max_gap_frames: 2, max_dist_m: 2.5, max_angle_deg: 90.0, redraw_prob: 1.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3
  redraw_deg: 12.0
train:
  name: gridnet-universal-keyframe
  init_from: runs/gridnet-universal-context
  epochs: 3
  pairs_per_epoch: 20000
  lr: 0.0001
  warmup_steps: 100
