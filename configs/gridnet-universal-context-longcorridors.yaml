# Experiment (issue #12): the shipped network's fourth stage (configs/gridnet-universal-context.yaml) trained again
# from the third with the long, bare corridor loops of configs/sim-long-corridors.yaml added: their 10 Hz pairs and
# their keyframe pairs (at least 0.5 m apart, up to 40 frames / 2 m / 90 deg). There the 15 m grid often holds two
# parallel walls only, and the context grid must be read to tell the step. No real log's labels but freiburg-079's
# first 60 % (as the shipped stage); intel and aces held out.
#   python -m data_tools.simulate --config configs/sim-long-corridors.yaml --out data/sim-long-corridors
#   python -m gridodom.train --config configs/gridnet-universal-context-longcorridors.yaml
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
    - {root: data/sim-long-corridors, weight: 0.5}
    - {root: data/sim-long-corridors, weight: 1.5, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, min_dist_m: 0.5, redraw_prob: 1.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3
  redraw_deg: 12.0
train:
  name: gridnet-universal-context-longcorridors
  init_from: runs/gridnet-universal-redraw
  init_widen: true
  epochs: 5
  pairs_per_epoch: 25000
  lr: 0.0003
  warmup_steps: 100
