# The second paper's 1D panoramic-scan network (baselines.scan1d) on the default simulated data set,
# through the project's trainer: python -m gridodom.train --config configs/scan1d.yaml
# Reconstructed layer table (see baselines/scan1d/model.py): Conv1D 8, 8, 32, 128, 128 (kernel 3,
# max pool 3 each) -> Dense 256 -> 3 + 6 outputs: 98,089 parameters (96,547 with uncertainty: none).
# Paper-faithful options (model.args is a free mapping: --set replaces it whole, the builder's
# defaults fill the rest):
#   --set 'model.args={uncertainty: none, target_scaling: paper}' --set train.loss=l1
# the paper's 4x augmentation = pairs of gap 1 and 2 (the odd and even subsequences) x reversed order:
#   --set data.max_gap_frames=2 --set augment.swap_prob=0.5 --set augment.rotate_deg=0
#   --set augment.beam_dropout=0
grid:
  size_cells: 224  # unused by the 1D encoder (kept so that the config mirrors TrainRoot)
  span_m: 15.0
  robot_radius_m: 0.2
model:
  name: scan1d  # scan1d | scan1d-large (two more dense layers)
  plugin: baselines.scan1d  # registers the bins1d encoder and the scan1d models
  encoder: ''  # '' = the model's declared encoder (bins1d)
  encoder_args:
    beta_deg: 1.0  # bin width (deg): N = 360 / beta = 360 bins, the paper's final choice
    max_range_m: 12.0  # RPLidar A2 range; returns at or beyond it leave the bin empty
    normalise: false  # false: ranges in metres (the paper); true: range / max_range_m
  args:
    channels: [8, 8, 32, 128, 128]  # Conv1D widths, each followed by ReLU and max pool
    kernel_size: 3  # Conv1D kernel ("same" padding)
    pool: 3  # max pool size = stride: 360 -> 120 -> 40 -> 13 -> 4 -> 1
    dense: [256]  # hidden dense widths
    circular: false  # true: wrap-around padding (a 360 deg scan is a circle)
    batchnorm: false  # BatchNorm after each convolution (the paper: none)
    dropout: 0.0  # dropout after each hidden dense layer
    uncertainty: cholesky  # cholesky (full covariance, 6 more outputs) | none (the paper's 3 outputs)
    target_scaling: standard  # standard (training mean / std) | paper (m, m, deg / 100)
    detach_uncertainty: true  # the NLL trains only the uncertainty head (else it starves the pose)
data:
  root: data/sim-default  # the same data set as gridnet; simulated when missing
  build_default: true
  sim_config: ''
  max_gap_frames: 2  # pairs of gap 1 and 2: the paper's odd and even subsequences
  max_dist_m: 0.5  # same pair limits as gridnet
  max_angle_deg: 10.0
  val_max_steps: 400
train:
  name: scan1d  # run folder runs/scan1d
  out_dir: runs
  seed: 0
  epochs: 10  # passes of pairs_per_epoch pairs (~8-14 min on 2 shared CPU cores)
  pairs_per_epoch: 80000
  batch_size: 64  # the paper: 32; 64 trains ~30 % more pairs/s here
  lr: 0.001  # peak learning rate (the paper: Adam 1e-4 over 500 epochs, too long here)
  min_lr: 1.0e-05
  warmup_steps: 300
  weight_decay: 0.0001
  grad_clip: 5.0
  loss: l1+nll  # l1 | nll | l1+nll (l1 with uncertainty: none)
  device: cpu
  amp: false  # the network is small: fp32 is as fast on CPU and exact
  threads: 0
  ckpt_every_steps: 500
  log_every_steps: 50
  eval_precision: fp32
  eval_test: true
  score_lever_m: 2.0
  progress: true
augment:
  rotate_deg: 180.0  # the project's rotation augmentation (label exact); the paper: 0
  swap_prob: 0.5  # reversed order (the paper's augmentation)
  beam_dropout: 0.1  # the paper: 0
  range_noise_m: 0.0
