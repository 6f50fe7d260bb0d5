# A study for the cost issue (results/cost/README.md), not the shipped network: the shipped network's input and
# data (gridnet-universal-context.yaml's mix: the simulator's three scanners, 10 Hz pairs and wide re-drawn ones, and
# CSM labels of freiburg-079's first 60 %, made from its scans alone) on a trunk of half the width, (8, 16, 32, 64,
# 128) channels: a quarter of the multiply-adds (its cost and figures in results/cost/README.md). Trained from
# scratch in one stage; the data as at the top of gridnet-universal.yaml, then
#   python -m gridodom.train --config configs/gridnet-lite.yaml
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
model:
  name: gridnet
  encoder: grid-context
  encoder_args: {context_span_m: 45.0}
  args: {channels: [8, 16, 32, 64, 128]}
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
  name: gridnet-lite
  epochs: 16
  pairs_per_epoch: 25000  # 400,000 pairs
  lr: 0.001
  warmup_steps: 300
  eval_test: false
