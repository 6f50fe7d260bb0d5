# Experiment (issue #12), not shipped: the shipped network's fourth stage trained again from the third
# (configs/gridnet-universal-context.yaml: context grids widened in at zero weights) with the simulator's keyframe
# pairs at least 0.7 m apart weighted up (data.mix[].min_dist_m), so that the context grid is learnt on ~1 m steps
# along corridors from the start, not fine-tuned in afterwards. No real log's labels but freiburg-079's first 60 %
# (as the shipped stage); intel and aces held out.
#   python -m gridodom.train --config configs/gridnet-universal-context-corridor.yaml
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
  name: gridnet-universal-context-corridor
  init_from: runs/gridnet-universal-redraw
  init_widen: true
  epochs: 5
  pairs_per_epoch: 25000
  lr: 0.0003
  warmup_steps: 100
