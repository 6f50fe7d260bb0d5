grid:
  size_cells: 224
  span_m: 15.0
  robot_radius_m: 0.2
model:
  name: gridnet
  plugin: ''
  encoder: grid-context
  encoder_args:
    context_span_m: 45.0
  args: {}
data:
  root: data/sim-universal
  build_default: false
  sim_config: ''
  max_gap_frames: 3
  max_dist_m: 0.5
  max_angle_deg: 10.0
  val_max_steps: 400
  mix:
  - root: data/sim-universal
    splits:
    - train
    weight: 0.75
    max_gap_frames: 40
    max_dist_m: 2.0
    max_angle_deg: 90.0
    min_dist_m: 0.0
    redraw_prob: 1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/sim-sick
    splits:
    - train
    weight: 0.75
    max_gap_frames: 0
    max_dist_m: 0.0
    max_angle_deg: 0.0
    min_dist_m: 0.0
    redraw_prob: -1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/sim-sick
    splits:
    - train
    weight: 0.5
    max_gap_frames: 40
    max_dist_m: 2.0
    max_angle_deg: 90.0
    min_dist_m: 0.0
    redraw_prob: 1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/sim-default
    splits:
    - train
    weight: 0.5
    max_gap_frames: 0
    max_dist_m: 0.0
    max_angle_deg: 0.0
    min_dist_m: 0.0
    redraw_prob: -1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/labels/freiburg-079-cut
    splits:
    - train
    weight: 0.75
    max_gap_frames: 0
    max_dist_m: 0.0
    max_angle_deg: 0.0
    min_dist_m: 0.0
    redraw_prob: -1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/labels/freiburg-079-cut
    splits:
    - train
    weight: 0.75
    max_gap_frames: 40
    max_dist_m: 2.0
    max_angle_deg: 90.0
    min_dist_m: 0.0
    redraw_prob: 1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/sim-long-corridors
    splits:
    - train
    weight: 0.5
    max_gap_frames: 0
    max_dist_m: 0.0
    max_angle_deg: 0.0
    min_dist_m: 0.0
    redraw_prob: -1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  - root: data/sim-long-corridors
    splits:
    - train
    weight: 1.5
    max_gap_frames: 40
    max_dist_m: 2.0
    max_angle_deg: 90.0
    min_dist_m: 0.5
    redraw_prob: 1.0
    redraw_m: 0.0
    redraw_deg: 0.0
  weight: 1.0
train:
  name: gridnet-universal-context-longcorridors
  out_dir: runs
  seed: 0
  epochs: 5
  pairs_per_epoch: 25000
  batch_size: 64
  lr: 0.0003
  min_lr: 1.0e-05
  warmup_steps: 100
  weight_decay: 0.0001
  grad_clip: 5.0
  loss: l1+nll
  device: cpu
  amp: true
  threads: 0
  ckpt_every_steps: 250
  log_every_steps: 25
  eval_precision: auto
  eval_test: true
  init_from: runs/gridnet-universal-redraw
  init_widen: true
  score_lever_m: 2.0
  progress: true
augment:
  rotate_deg: 180.0
  swap_prob: 0.5
  beam_dropout: 0.1
  range_noise_m: 0.0
  redraw_prob: 0.5
  redraw_m: 0.3
  redraw_deg: 12.0
