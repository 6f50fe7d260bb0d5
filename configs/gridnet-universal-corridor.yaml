# Experiment (issue #12), not shipped: the shipped network (fourth stage, configs/gridnet-universal-context.yaml)
# fine-tuned with its keyframe-spaced simulated pairs weighted up and only those at least 0.7 m apart
# (data.mix[].min_dist_m), so that most keyframe pairs are ~1 m steps and, in the corridor-loop buildings, need
# the 45 m context grid to tell how far the robot drove. On aces the wide matcher rarely fails when it sees no
# more than the context grid holds, the network often (figures: results/universal-network). No real log's labels
# added: intel and aces both stay held out.
#   python -m gridodom.train --config configs/gridnet-universal-corridor.yaml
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
    - {root: data/sim-universal, weight: 2.0, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, min_dist_m: 0.7, redraw_prob: 1.0}
    - {root: data/sim-sick, weight: 1.0, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, min_dist_m: 0.7, redraw_prob: 1.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3
  redraw_deg: 12.0
train:
  name: gridnet-universal-corridor
  init_from: runs/gridnet-universal-context
  epochs: 3
  pairs_per_epoch: 20000
  lr: 0.0001
  warmup_steps: 100
