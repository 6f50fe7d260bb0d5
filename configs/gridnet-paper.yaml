# gridnet at the first paper's scale, for a GPU: ~100,000 consecutive training pairs from 10 simulated
# trajectories of ~10,000 scans (configs/sim-paper.yaml, built into data/sim-paper when missing),
# pairs up to 3 frames apart within 0.5 m / 10 deg (~300,000), 20 passes, bf16 autocast.
#   python -m gridodom.train --config configs/gridnet-paper.yaml          (or torchrun --nproc_per_node N ...)
grid:
  size_cells: 224
  span_m: 15.0
  robot_radius_m: 0.2
model:
  name: gridnet
  plugin: ''
  encoder: ''
  encoder_args: {}
  args: {}
data:
  root: data/sim-paper  # built with sim_config when missing
  build_default: true
  sim_config: configs/sim-paper.yaml
  max_gap_frames: 3
  max_dist_m: 0.5
  max_angle_deg: 10.0
  val_max_steps: 0  # validate on every val step
train:
  name: gridnet-paper
  out_dir: runs
  seed: 0
  epochs: 20
  pairs_per_epoch: 0  # every training pair once per epoch
  batch_size: 128
  lr: 0.001
  min_lr: 1.0e-05
  warmup_steps: 1000
  weight_decay: 0.0001
  grad_clip: 5.0
  loss: l1+nll
  device: cuda
  amp: true
  threads: 0
  ckpt_every_steps: 1000
  log_every_steps: 50
  eval_precision: auto
  eval_test: true
  score_lever_m: 2.0
  progress: true
augment:
  rotate_deg: 0.0
  swap_prob: 0.5
  beam_dropout: 0.1
  range_noise_m: 0.0
