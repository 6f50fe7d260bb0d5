# Tiny config for tests: a 64-cell grid and a narrow network, seconds on a CPU.
grid:
  size_cells: 64  # cells per side
  span_m: 15.0  # metres per side
  robot_radius_m: 0.2  # inflation radius
model:
  name: gridnet
  args:
    channels: [4, 8, 8]  # conv widths: 64 -> 30 -> 13 -> 5
    head_hidden: [16]  # FC widths
data:
  root: data/tiny  # tests point this at a temporary synthetic dataset
  build_default: false
  max_gap_frames: 2
  max_dist_m: 0.5
  max_angle_deg: 10.0
  val_max_steps: 20
train:
  name: tiny
  seed: 0
  epochs: 2
  pairs_per_epoch: 96
  batch_size: 8
  lr: 1.0e-3
  min_lr: 1.0e-4
  warmup_steps: 4
  ckpt_every_steps: 5
  log_every_steps: 2
  threads: 1
  eval_precision: fp32
  amp: false
  progress: false
augment:
  rotate_deg: 180.0
  swap_prob: 0.5
  beam_dropout: 0.1
  range_noise_m: 0.005
