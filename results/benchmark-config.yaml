out: results
runs: runs/compare
benchmarks:
- name: sim
  data: data/sim-default
  split: test
  build:
  - data_tools.simulate
  - --config
  - configs/sim.yaml
  - --out
  - data/sim-default
  skip: 1
  max_steps: null
  methods: []
  description: simulated test worlds never seen in training, RPLidar-A2-like scanner
    at 10 Hz
  table2: true
  calibration:
    data: data/sim-default
    split: val
    max_steps: 100
- name: freiburg-079
  data: data/carmen/freiburg-079
  split: test
  build:
  - data_tools.carmen
  - data/logs/freiburg-079-corrected.log.gz
  - --out
  - data/carmen/freiburg-079
  - --name
  - freiburg-079
  - --split
  - test
  skip: 1
  max_steps: null
  methods: []
  description: 'real CARMEN log, SICK 180 deg at about 10 Hz; reference: the SLAM-corrected
    poses'
  table2: true
  calibration: null
- name: freiburg-079-last30
  data: data/carmen/freiburg-079-cut
  split: test
  build:
  - data_tools.carmen
  - data/logs/freiburg-079-corrected.log.gz
  - --out
  - data/carmen/freiburg-079-cut
  - --name
  - freiburg-079
  - --cut
  - 0.6,0.1,0.3
  skip: 1
  max_steps: null
  methods: []
  description: the last 30 % of freiburg-079, held out from the fine-tuned networks
    (trained on its first 60 %, validated on the next 10 %)
  table2: false
  calibration:
    data: data/carmen/freiburg-079-cut
    split: val
    max_steps: null
- name: intel
  data: data/carmen/intel
  split: test
  build:
  - data_tools.carmen
  - data/logs/intel-corrected.log.gz
  - --out
  - data/carmen/intel
  - --name
  - intel
  - --split
  - test
  skip: 1
  max_steps: null
  methods: []
  description: real CARMEN log, keyframes up to ~1.5 m / ~80 deg apart (large-motion
    regime)
  table2: false
  calibration: null
- name: aces
  data: data/carmen/aces
  split: test
  build:
  - data_tools.carmen
  - data/logs/aces-corrected.log.gz
  - --out
  - data/carmen/aces
  - --name
  - aces
  - --split
  - test
  skip: 1
  max_steps: null
  methods: []
  description: real CARMEN log, keyframes ~1 m apart (large-motion regime)
  table2: false
  calibration: null
- name: hard-corridor
  data: data/sim-hard-corridor
  split: test
  build:
  - data_tools.simulate
  - --config
  - configs/sim-hard-corridor.yaml
  - --out
  - data/sim-hard-corridor
  skip: 1
  max_steps: null
  methods: []
  description: simulated long featureless corridor
  table2: false
  calibration:
    data: data/sim-default
    split: val
    max_steps: 100
- name: hard-fastturn
  data: data/sim-hard-fastturn
  split: test
  build:
  - data_tools.simulate
  - --config
  - configs/sim-hard-fastturn.yaml
  - --out
  - data/sim-hard-fastturn
  skip: 1
  max_steps: null
  methods: []
  description: simulated fast turns (spinning in place at ~1.5 rad/s)
  table2: false
  calibration:
    data: data/sim-default
    split: val
    max_steps: 100
- name: hard-people
  data: data/sim-hard-people
  split: test
  build:
  - data_tools.simulate
  - --config
  - configs/sim-hard-people.yaml
  - --out
  - data/sim-hard-people
  skip: 1
  max_steps: null
  methods: []
  description: simulated people walking through the scene
  table2: false
  calibration:
    data: data/sim-default
    split: val
    max_steps: 100
- name: hard-fov180
  data: data/sim-hard-fov180
  split: test
  build:
  - data_tools.simulate
  - --config
  - configs/sim-hard-fov180.yaml
  - --out
  - data/sim-hard-fov180
  skip: 1
  max_steps: null
  methods: []
  description: simulated 180 degree field of view
  table2: false
  calibration:
    data: data/sim-default
    split: val
    max_steps: 100
methods:
- name: gridnet
  factory: network
  args:
    precision: auto
  checkpoint: runs/gridnet/best.pt
  train:
  - gridodom.train
  benchmarks:
  - sim
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: 'the grid network trained on the default simulator, on pairs within
    0.5 m / 10 deg: too narrow for the keyframe steps of intel and aces'
  max_steps: null
  family: learned
  odometry: false
- name: gridnet-ft
  factory: network
  args:
    precision: auto
    name: gridnet-ft
  checkpoint: runs/gridnet-ft-freiburg/best.pt
  train:
  - gridodom.train
  - --config
  - configs/gridnet-finetune-freiburg.yaml
  benchmarks:
  - freiburg-079-last30
  - intel
  - aces
  description: gridnet fine-tuned on the first 60 % of freiburg-079, still on pairs
    within 0.5 m / 10 deg
  max_steps: null
  family: learned
  odometry: false
- name: seed001
  factory: network
  args:
    precision: auto
  checkpoint: runs/seed001/best.pt
  train:
  - gridodom.train
  - --config
  - configs/seed001.yaml
  benchmarks:
  - sim
  - freiburg-079
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: the first paper's network as published, trained on the default simulator
  max_steps: null
  family: learned
  odometry: false
- name: scan1d
  factory: network
  args:
    precision: fp32
  checkpoint: runs/scan1d/best.pt
  train:
  - gridodom.train
  - --config
  - configs/scan1d.yaml
  benchmarks:
  - sim
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: the second paper's 1D network on 360 deg range bins (12 m), trained
    on the default simulator on pairs within 0.5 m / 10 deg
  max_steps: null
  family: learned
  odometry: false
- name: hybrid
  factory: hybrid
  args: {}
  checkpoint: runs/gridnet/best.pt
  train:
  - gridodom.train
  benchmarks:
  - sim
  - freiburg-079
  - freiburg-079-last30
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: gridnet's estimate and covariance centre a small exact CSM window,
    which moves, or widens to the full window, when its best lies on the border or
    scores poorly
  max_steps: null
  family: hybrid
  odometry: false
- name: hybrid-ft
  factory: hybrid
  args:
    name: hybrid-ft
  checkpoint: runs/gridnet-ft-freiburg/best.pt
  train:
  - gridodom.train
  - --config
  - configs/gridnet-finetune-freiburg.yaml
  benchmarks:
  - freiburg-079-last30
  description: the hybrid with the fine-tuned gridnet as its proposal
  max_steps: null
  family: hybrid
  odometry: false
- name: gridnet-universal
  factory: network
  args:
    precision: auto
    name: gridnet-universal
  checkpoint: pretrained
  train: []
  benchmarks:
  - sim
  - freiburg-079-last30
  - intel
  - aces
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: 'the shipped network (pretrained), 15 m + 45 m grids: 2 passes of the
    shipped coarse network, then 1 of its own; each scan also matched to a keyframe
    behind it alike, fused by a Kalman filter'
  max_steps: null
  family: learned
  odometry: false
- name: gridnet-universal-smoothed
  factory: network
  args:
    precision: auto
    name: gridnet-universal-smoothed
    keyframe_smooth: true
  checkpoint: pretrained
  train: []
  benchmarks:
  - sim
  - freiburg-079-last30
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: 'gridnet-universal offline (evaluate --keyframe-smooth): after the
    filter, a Rauch-Tung-Striebel pass back along each keyframe''s scans'
  max_steps: null
  family: learned
  odometry: false
- name: gridnet-universal-search
  factory: network
  args:
    precision: auto
    name: gridnet-universal-search
    preset: keyframe-search
  checkpoint: pretrained
  train: []
  benchmarks:
  - intel
  - aces
  description: 'the shipped network on keyframe logs (preset keyframe-search): the
    coarse network walks 10 starts, this one finishes the 3 best, checked backward
    and by scan agreement, with a motion model'
  max_steps: null
  family: learned
  odometry: false
- name: hybrid-universal
  factory: hybrid
  args:
    name: hybrid-universal
    preset: stream
  checkpoint: pretrained
  train: []
  benchmarks:
  - sim
  - freiburg-079-last30
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: 'the 10 Hz hybrid of gridodom odometry (preset stream): one pass of
    the shipped network centres a small window of every heading'
  max_steps: null
  family: hybrid
  odometry: false
- name: hybrid-universal-wide
  factory: hybrid
  args:
    name: hybrid-universal-wide
    preset: keyframe-wide
  checkpoint: pretrained
  train: []
  benchmarks:
  - intel
  - aces
  description: 'the keyframe hybrid of gridodom odometry (preset keyframe-wide): the
    shipped network behind the coarse one''s screen sets a small window; failed, border,
    poor, short or unsure steps go to csm-bnb-wide'
  max_steps: null
  family: hybrid
  odometry: false
- name: hybrid-coarse-wide
  factory: hybrid
  args:
    name: hybrid-coarse-wide
    preset: keyframe-coarse
  checkpoint: pretrained-coarse
  train: []
  benchmarks:
  - intel
  - aces
  description: 'the coarse network''s keyframe hybrid (preset keyframe-coarse, --checkpoint
    pretrained-coarse): its 6-pass search centres a small window; failed, border,
    poor, short or unsure steps go to csm-bnb-wide'
  max_steps: null
  family: hybrid
  odometry: false
- name: hybrid-universal-lean
  factory: hybrid
  args:
    name: hybrid-universal-lean
    preset: keyframe-lean
  checkpoint: pretrained
  train: []
  benchmarks:
  - intel
  - aces
  description: 'the keyframe hybrid asking the network less (preset keyframe-lean):
    two starts turned by the pair''s heading proposal, 8 passes a pair instead of
    ~40'
  max_steps: null
  family: hybrid
  odometry: false
- name: csm-bnb
  factory: csm
  args:
    config: configs/csm.yaml
  checkpoint: ''
  train: []
  benchmarks:
  - sim
  - freiburg-079
  - freiburg-079-last30
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: correlative scan matcher, exact branch and bound at 0.02 m, +-0.4 m
    / +-20 deg around zero motion, sub-cell refinement
  max_steps: null
  family: matcher
  odometry: false
- name: csm-exhaustive
  factory: csm
  args:
    config: configs/csm.yaml
    overrides:
    - matcher.method=exhaustive
    name: csm-exhaustive
  checkpoint: ''
  train: []
  benchmarks:
  - sim
  description: the exhaustive reference search (the same optimum as csm-bnb) on the
    first 100 steps of each test sequence
  max_steps: 100
  family: matcher
  odometry: false
- name: csm-bnb-wide
  factory: csm_coarse_to_fine
  args:
    config: configs/csm.yaml
    preset: wide
    name: csm-bnb-wide
  checkpoint: ''
  train: []
  benchmarks:
  - intel
  - aces
  description: 'the CSM for keyframe logs: a +-2 m / +-45 deg window on a blurred
    field (branch and bound) centring a small sharp one (exhaustive)'
  max_steps: null
  family: matcher
  odometry: false
- name: csm-bnb-odom
  factory: csm
  args:
    config: configs/csm.yaml
    preset: csm-odom
    name: csm-bnb-odom
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - intel
  - aces
  description: the CSM (0.02 m) with a +-0.5 m / +-20 deg window centred on the wheel-odometry
    increment
  max_steps: null
  family: matcher
  odometry: true
- name: csm-bnb-odom-prior
  factory: csm
  args:
    config: configs/csm.yaml
    preset: csm-odom-prior
    name: csm-bnb-odom-prior
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: 'csm-bnb-odom with the odometry increment as a prior in the score (Olson''s
    p(z | x) p(x | u)): the posterior''s optimum and covariance'
  max_steps: null
  family: matcher
  odometry: true
- name: csm-bnb-odom-prior-sigma-auto
  factory: csm_sigma_auto
  args:
    config: configs/csm.yaml
    preset: csm-odom-prior
    name: csm-bnb-odom-prior-sigma-auto
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: 'csm-bnb-odom-prior with its likelihood sigma chosen per log from the
    log''s own scans: the one whose chained scan triplets agree best in heading'
  max_steps: null
  family: matcher
  odometry: true
- name: csm-bnb-odom-prior-sim
  factory: csm
  args:
    config: configs/csm-sim.yaml
    preset: csm-odom-prior
    overrides:
    - matcher.prior_outlier_weight=0.0
    - matcher.refine_with_prior=true
    name: csm-bnb-odom-prior-sim
  checkpoint: ''
  train: []
  benchmarks:
  - sim
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: csm-bnb-odom-prior with the odometry noise fitted to the simulated
    robot (configs/csm-sim.yaml, from csm fit-noise), its refinement weighing the
    prior
  max_steps: null
  family: matcher
  odometry: true
- name: karto
  factory: karto
  args:
    config: configs/csm.yaml
  checkpoint: ''
  train: []
  benchmarks:
  - sim
  - freiburg-079
  - freiburg-079-last30
  - hard-corridor
  - hard-fastturn
  - hard-people
  - hard-fov180
  description: the Karto peer (karto-scanmatcher, OpenKarto's matcher used by slam_toolbox),
    +-0.4 m / +-20 deg at 0.01 m
  max_steps: null
  family: peer
  odometry: false
- name: karto-wide
  factory: karto
  args:
    config: configs/csm.yaml
    overrides:
    - karto.search_size_m=3.2
    - karto.coarse_angle_offset_deg=45.0
    - karto.resolution_m=0.02
    - karto.smear_deviation_m=0.2
    name: karto-wide
  checkpoint: ''
  train: []
  benchmarks:
  - intel
  - aces
  description: 'the Karto peer for keyframe logs: +-1.6 m / +-45 deg at 0.02 m, smear
    deviation 0.2 m, no distance penalty'
  max_steps: null
  family: peer
  odometry: false
- name: karto-odom
  factory: karto
  args:
    config: configs/csm.yaml
    overrides:
    - karto.use_odometry_prior=true
    - karto.search_size_m=1.0
    - karto.coarse_angle_offset_deg=20.0
    - karto.resolution_m=0.02
    - karto.smear_deviation_m=0.15
    - karto.penalize=true
    name: karto-odom
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - intel
  - aces
  description: 'the Karto peer with odometry: +-0.5 m / +-20 deg centred on the odometry
    increment, 0.02 m, smear deviation 0.15 m, distance penalty on'
  max_steps: null
  family: peer
  odometry: true
- name: csm-bnb-odom-fused
  factory: csm_fused
  args:
    config: configs/csm.yaml
    preset: fused
    name: csm-bnb-odom-fused
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - intel
  - aces
  description: csm-bnb-odom fused with the wheel-odometry increment by their covariances
    (baselines.fusion)
  max_steps: null
  family: matcher
  odometry: true
- name: small-gicp-icp-odom
  factory: small_gicp
  args:
    name: small-gicp-icp-odom
    registration_type: ICP
    downsampling_resolution_m: 0.1
    max_correspondence_distance_m: 0.25
    use_odometry_prior: true
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: small_gicp point-to-point ICP from the odometry increment, 0.1 m downsampling,
    0.25 m correspondences, 1 thread
  max_steps: null
  family: peer
  odometry: true
- name: small-gicp-gicp-odom
  factory: small_gicp
  args:
    name: small-gicp-gicp-odom
    registration_type: GICP
    downsampling_resolution_m: 0.05
    max_correspondence_distance_m: 0.5
    use_odometry_prior: true
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: small_gicp GICP on the scan stacked at z = -0.5/0/0.5 m, from the odometry
    increment, 0.05 m downsampling, 0.5 m correspondences, 1 thread
  max_steps: null
  family: peer
  odometry: true
- name: small-gicp-icp
  factory: small_gicp
  args:
    name: small-gicp-icp
    registration_type: ICP
    downsampling_resolution_m: 0.1
    max_correspondence_distance_m: 0.25
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: small_gicp point-to-point ICP as small-gicp-icp-odom, started from
    zero motion (no wheel odometry)
  max_steps: null
  family: peer
  odometry: false
- name: kiss-icp
  factory: kiss_icp
  args:
    name: kiss-icp
    voxel_size_m: 0.25
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: KISS-ICP (scan to local map, points at z = 0) with its own constant-velocity
    prediction, 0.25 m voxels, 1 thread
  max_steps: null
  family: peer
  odometry: false
- name: kiss-icp-odom
  factory: kiss_icp
  args:
    name: kiss-icp-odom
    voxel_size_m: 0.25
    use_odometry_prior: true
  checkpoint: ''
  train: []
  benchmarks:
  - freiburg-079
  - freiburg-079-last30
  - intel
  - aces
  description: KISS-ICP with the odometry increment as its prediction, 0.25 m voxels,
    1 thread
  max_steps: null
  family: peer
  odometry: true
- name: zero-motion
  factory: zero_motion
  args: {}
  checkpoint: ''
  train: []
  benchmarks: []
  description: every step estimated as no motion
  max_steps: null
  family: floor
  odometry: false
- name: raw-odometry
  factory: raw_odometry
  args: {}
  checkpoint: ''
  train: []
  benchmarks: []
  description: the wheel-odometry increments as they are
  max_steps: null
  family: floor
  odometry: true
skip_study:
  benchmarks:
  - sim
  - freiburg-079
  skips:
  - 1
  - 2
  - 4
  - 8
  methods:
  - gridnet
  - hybrid
  - csm-bnb
  - karto
  - zero-motion
  max_steps: 300
quick_max_steps: 40
quick_benchmarks:
- sim
- freiburg-079
plots: true
timing_rounds: 5
timing_max_turn_s: 3.0
overlay_methods:
- gridnet
- gridnet-ft
- hybrid
- hybrid-ft
- csm-bnb
- csm-bnb-wide
- csm-bnb-odom
- csm-bnb-odom-prior
- csm-bnb-odom-fused
- karto
- karto-odom
- small-gicp-icp-odom
- kiss-icp-odom
readme_regimes:
  10 Hz sim:
  - sim
  10 Hz real:
  - freiburg-079-last30
  keyframe real:
  - intel
  - aces
