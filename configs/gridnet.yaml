# The default run (= the TrainRoot defaults; `python -m gridodom.train` with no arguments):
# gridnet on the default simulated data set (built with configs/sim.yaml when missing),
# about 12 minutes on 2 idle CPU cores with bf16 autocast (~440 training pairs/s), then evaluated
# on the test split.
grid:
  size_cells: 224  # cells per side of each scan's grid (the first paper: 224)
  span_m: 15.0  # metres per side, robot at the centre (the first paper: 15 m)
  robot_radius_m: 0.2  # hits inflated by this radius (robot safety radius)
model:
  name: gridnet  # registered model: gridnet, seed001, or a plugin's
  plugin: ''  # module imported first so that it registers its models
  encoder: ''  # input encoder; '' = the model's declared default (grid)
  encoder_args: {}  # extra encoder arguments
  args: {}  # gridnet builder arguments (defaults: channels [16, 32, 64, 128, 256], head_hidden [256])
data:
  root: data/sim-default  # dataset folder; the default is simulated when missing
  build_default: true  # simulate the default data set when missing
  sim_config: ''  # simulator config ('' = configs/sim.yaml)
  max_gap_frames: 3  # training pairs (i, j) with 1 <= j - i <= this ...
  max_dist_m: 0.5  # ... within this translation (the first paper: 0.5 m)
  max_angle_deg: 10.0  # ... and this rotation (the first paper: 10 deg)
  val_max_steps: 400  # per-epoch validation: first N consecutive steps of each val sequence
train:
  name: gridnet  # run folder runs/<name>
  out_dir: runs  # parent folder of runs
  seed: 0  # weights, pair order, augmentation
  epochs: 10  # passes of pairs_per_epoch pairs
  pairs_per_epoch: 30000  # pairs per epoch (0 = every pair once)
  batch_size: 64  # global batch
  lr: 0.001  # peak learning rate (AdamW)
  min_lr: 1.0e-05  # end of the cosine decay
  warmup_steps: 300  # linear warm-up (keeps ReLU units alive)
  weight_decay: 0.0001  # AdamW weight decay
  grad_clip: 5.0  # gradient norm clip
  loss: l1+nll  # l1 | nll | l1+nll
  device: cpu  # cpu | cuda
  amp: true  # bf16 autocast where supported
  threads: 0  # 0 = auto (fastest thread count, re-measured)
  ckpt_every_steps: 250  # also write last.pt every N steps
  log_every_steps: 25  # train_log.csv interval
  eval_precision: auto  # validation/test inference: fp32 | bf16 | auto
  eval_test: true  # evaluate the best checkpoint on the test split at the end
  score_lever_m: 2.0  # val score = rms_trans_m + lever * rms_rot_rad
  progress: true  # progress bar
augment:
  rotate_deg: 180.0  # rotate both scans by U(-a, a) (label exact)
  swap_prob: 0.5  # swap the scans, label inverted
  beam_dropout: 0.1  # per-scan beam dropout probability U(0, this)
  range_noise_m: 0.0  # Gaussian range noise sigma
