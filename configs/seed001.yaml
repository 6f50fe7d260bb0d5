# The first paper's network as published (gridodom.models.seed001): three one-output networks for
# x, y and theta, each conv 5x5/2 x (16, 32, 64, 128, 256) + BatchNorm + ReLU, FC 4096 -> 256 -> 16 -> 1;
# L1 loss, Adam 1e-4, no augmentation, on the default simulated data set, to reproduce its row.
# The paper trained with batch 1; batch 32 and 4 epochs of 20,000 pairs (80,000 pairs, ~10-15 min on
# 2 CPU cores: 3 trunks run at about a third of gridnet's speed) keep it inside the comparison's budget.
# Longer (closer to the paper): --set train.epochs=12 --set train.pairs_per_epoch=30000, or --device cuda.
# No uncertainty head: the trainer fits a constant
# covariance on the validation split.
grid:
  size_cells: 224  # the paper: 224 x 224 cells
  span_m: 15.0  # the paper: 15 m
  robot_radius_m: 0.2  # the paper: robot safety radius
model:
  name: seed001
  plugin: ''
  encoder: ''
  encoder_args: {}
  args:
    channels: [16, 32, 64, 128, 256]  # conv widths (the paper)
    fc: [256, 16]  # hidden FC widths: 4096 -> 256 -> 16 -> 1 (the paper)
data:
  root: data/sim-default
  build_default: true
  sim_config: ''
  max_gap_frames: 3
  max_dist_m: 0.5  # the paper: pairs within 0.5 m ...
  max_angle_deg: 10.0  # ... and 10 degrees
  val_max_steps: 400
train:
  name: seed001
  out_dir: runs
  seed: 0
  epochs: 4
  pairs_per_epoch: 20000
  batch_size: 32  # the paper: 1
  lr: 0.0001  # the paper: Adam 1e-4
  min_lr: 1.0e-06
  warmup_steps: 300
  weight_decay: 0.0  # plain Adam
  grad_clip: 0.0  # the paper: none
  loss: l1  # the paper: L1
  device: cpu
  amp: true
  threads: 0
  ckpt_every_steps: 250
  log_every_steps: 25
  eval_precision: auto
  eval_test: true
  score_lever_m: 2.0
  progress: true
augment:
  rotate_deg: 0.0  # the paper: no augmentation
  swap_prob: 0.0
  beam_dropout: 0.0
  range_noise_m: 0.0
