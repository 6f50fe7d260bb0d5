# Every method on every benchmark: gridodom compare --config configs/benchmark.yaml [--out results] [--quick]
# Mirrors gridodom.commands.compare.spec.CompareConfig; how each row was chosen: results/methods/README.md.
out: results
runs: runs/compare
quick_max_steps: 40
quick_benchmarks: [sim, freiburg-079]
# after a benchmark's rows ran, each is timed again, the rows taking turns on the same pairs (5 blocks of 256
# spread over its sequences; a row slower than 3 s a turn on fewer): where the machine's speed drifts, rows run
# minutes apart do not compare
timing_rounds: 5
timing_max_turn_s: 3.0
# the README's what-to-expect table: regime -> the benchmarks it averages over
readme_regimes: {"10 Hz sim": [sim], "10 Hz real": [freiburg-079-last30], "keyframe real": [intel, aces]}
# the methods drawn in the trajectory overlays (all of them is unreadable); redraw after a change with
# gridodom compare --redraw
overlay_methods: [gridnet, gridnet-ft, hybrid, hybrid-ft, csm-bnb, csm-bnb-wide, csm-bnb-odom, csm-bnb-odom-prior, csm-bnb-odom-fused, karto, karto-odom, small-gicp-icp-odom, kiss-icp-odom]
benchmarks:
  - name: sim
    description: "simulated test worlds never seen in training, RPLidar-A2-like scanner at 10 Hz"
    data: data/sim-default
    build: [data_tools.simulate, --config, configs/sim.yaml, --out, data/sim-default]
    split: test
    table2: true
    calibration: {data: data/sim-default, split: val, max_steps: 100}  # the simulator's val worlds (same sensor)
  - name: freiburg-079
    description: "real CARMEN log, SICK 180 deg at about 10 Hz; reference: the SLAM-corrected poses"
    data: data/carmen/freiburg-079
    build: [data_tools.carmen, data/logs/freiburg-079-corrected.log.gz, --out, data/carmen/freiburg-079, --name, freiburg-079, --split, test]
    split: test
    table2: true
  - name: freiburg-079-last30
    description: "the last 30 % of freiburg-079, held out from the fine-tuned networks (trained on its first 60 %, validated on the next 10 %)"
    data: data/carmen/freiburg-079-cut
    build: [data_tools.carmen, data/logs/freiburg-079-corrected.log.gz, --out, data/carmen/freiburg-079-cut, --name, freiburg-079, --cut, "0.6,0.1,0.3"]
    split: test
    calibration: {data: data/carmen/freiburg-079-cut, split: val, max_steps: null}  # the 10 % before the test part
  - name: intel
    description: "real CARMEN log, keyframes up to ~1.5 m / ~80 deg apart (large-motion regime)"
    data: data/carmen/intel
    build: [data_tools.carmen, data/logs/intel-corrected.log.gz, --out, data/carmen/intel, --name, intel, --split, test]
    split: test
  - name: aces
    description: "real CARMEN log, keyframes ~1 m apart (large-motion regime)"
    data: data/carmen/aces
    build: [data_tools.carmen, data/logs/aces-corrected.log.gz, --out, data/carmen/aces, --name, aces, --split, test]
    split: test
  - name: hard-corridor
    description: "simulated long featureless corridor"
    data: data/sim-hard-corridor
    build: [data_tools.simulate, --config, configs/sim-hard-corridor.yaml, --out, data/sim-hard-corridor]
    calibration: {data: data/sim-default, split: val, max_steps: 100}  # the simulator's val worlds (same sensor)
  - name: hard-fastturn
    description: "simulated fast turns (spinning in place at ~1.5 rad/s)"
    data: data/sim-hard-fastturn
    build: [data_tools.simulate, --config, configs/sim-hard-fastturn.yaml, --out, data/sim-hard-fastturn]
    calibration: {data: data/sim-default, split: val, max_steps: 100}  # the simulator's val worlds (same sensor)
  - name: hard-people
    description: "simulated people walking through the scene"
    data: data/sim-hard-people
    build: [data_tools.simulate, --config, configs/sim-hard-people.yaml, --out, data/sim-hard-people]
    calibration: {data: data/sim-default, split: val, max_steps: 100}  # the simulator's val worlds (same sensor)
  - name: hard-fov180
    description: "simulated 180 degree field of view"
    data: data/sim-hard-fov180
    build: [data_tools.simulate, --config, configs/sim-hard-fov180.yaml, --out, data/sim-hard-fov180]
    calibration: {data: data/sim-default, split: val, max_steps: 100}  # the simulator's val worlds (same sensor)
methods:
  - name: gridnet
    description: "the grid network trained on the default simulator, on pairs within 0.5 m / 10 deg: too narrow for the keyframe steps of intel and aces"
    family: learned
    factory: network
    args: {precision: auto}
    checkpoint: runs/gridnet/best.pt
    train: [gridodom.train]
    benchmarks: [sim, freiburg-079, freiburg-079-last30, intel, aces, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: gridnet-ft
    description: "gridnet fine-tuned on the first 60 % of freiburg-079, still on pairs within 0.5 m / 10 deg"
    family: learned
    factory: network
    args: {precision: auto, name: gridnet-ft}
    checkpoint: runs/gridnet-ft-freiburg/best.pt
    train: [gridodom.train, --config, configs/gridnet-finetune-freiburg.yaml]
    benchmarks: [freiburg-079-last30, intel, aces]
  - name: seed001
    description: "the first paper's network as published, trained on the default simulator"
    family: learned
    factory: network
    args: {precision: auto}
    checkpoint: runs/seed001/best.pt
    train: [gridodom.train, --config, configs/seed001.yaml]
    benchmarks: [sim, freiburg-079, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: scan1d
    description: "the second paper's 1D network on 360 deg range bins (12 m), trained on the default simulator on pairs within 0.5 m / 10 deg"
    family: learned
    factory: network
    args: {precision: fp32}
    checkpoint: runs/scan1d/best.pt
    train: [gridodom.train, --config, configs/scan1d.yaml]
    benchmarks: [sim, freiburg-079, freiburg-079-last30, intel, aces, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: hybrid
    description: "gridnet's estimate and covariance centre a small exact CSM window, which moves, or widens to the full window, when its best lies on the border or scores poorly"
    family: hybrid
    factory: hybrid
    checkpoint: runs/gridnet/best.pt
    train: [gridodom.train]
    benchmarks: [sim, freiburg-079, freiburg-079-last30, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: hybrid-ft
    description: "the hybrid with the fine-tuned gridnet as its proposal"
    family: hybrid
    factory: hybrid
    args: {name: hybrid-ft}
    checkpoint: runs/gridnet-ft-freiburg/best.pt
    train: [gridodom.train, --config, configs/gridnet-finetune-freiburg.yaml]
    benchmarks: [freiburg-079-last30]
  - name: gridnet-universal
    description: "the shipped network (pretrained), 15 m + 45 m grids: 2 passes of the shipped coarse network, then 1 of its own; each scan also matched to a keyframe behind it alike, fused by a Kalman filter"
    family: learned
    factory: network
    args: {precision: auto, name: gridnet-universal}
    checkpoint: pretrained
    benchmarks: [sim, freiburg-079-last30, intel, aces, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: gridnet-universal-smoothed
    description: "gridnet-universal offline (evaluate --keyframe-smooth): after the filter, a Rauch-Tung-Striebel pass back along each keyframe's scans"
    family: learned
    factory: network
    args: {precision: auto, name: gridnet-universal-smoothed, keyframe_smooth: true}
    checkpoint: pretrained
    benchmarks: [sim, freiburg-079-last30, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: gridnet-universal-search
    description: "the shipped network on keyframe logs (preset keyframe-search): the coarse network walks 10 starts, this one finishes the 3 best, checked backward and by scan agreement, with a motion model"
    family: learned
    factory: network
    args: {precision: auto, name: gridnet-universal-search, preset: keyframe-search}
    checkpoint: pretrained
    benchmarks: [intel, aces]
  - name: hybrid-universal
    description: "the 10 Hz hybrid of gridodom odometry (preset stream): one pass of the shipped network centres a small window of every heading"
    family: hybrid
    factory: hybrid
    args: {name: hybrid-universal, preset: stream}
    checkpoint: pretrained
    benchmarks: [sim, freiburg-079-last30, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: hybrid-universal-wide
    description: "the keyframe hybrid of gridodom odometry (preset keyframe-wide): the shipped network behind the coarse one's screen sets a small window; failed, border, poor, short or unsure steps go to csm-bnb-wide"
    family: hybrid
    factory: hybrid
    args: {name: hybrid-universal-wide, preset: keyframe-wide}
    checkpoint: pretrained
    benchmarks: [intel, aces]
  - name: hybrid-coarse-wide
    description: "the coarse network's keyframe hybrid (preset keyframe-coarse, --checkpoint pretrained-coarse): its 6-pass search centres a small window; failed, border, poor, short or unsure steps go to csm-bnb-wide"
    family: hybrid
    factory: hybrid
    args: {name: hybrid-coarse-wide, preset: keyframe-coarse}
    checkpoint: pretrained-coarse
    benchmarks: [intel, aces]
  - name: hybrid-universal-lean
    description: "the keyframe hybrid asking the network less (preset keyframe-lean): two starts turned by the pair's heading proposal, 8 passes a pair instead of ~40"
    family: hybrid
    factory: hybrid
    args: {name: hybrid-universal-lean, preset: keyframe-lean}
    checkpoint: pretrained
    benchmarks: [intel, aces]
  - name: csm-bnb
    description: "correlative scan matcher, exact branch and bound at 0.02 m, +-0.4 m / +-20 deg around zero motion, sub-cell refinement"
    family: matcher
    factory: csm
    args: {config: configs/csm.yaml}
    benchmarks: [sim, freiburg-079, freiburg-079-last30, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: csm-exhaustive
    factory: csm
    description: "the exhaustive reference search (the same optimum as csm-bnb) on the first 100 steps of each test sequence"
    family: matcher
    args: {config: configs/csm.yaml, overrides: [matcher.method=exhaustive], name: csm-exhaustive}
    benchmarks: [sim]
    max_steps: 100
  - name: csm-bnb-wide
    description: "the CSM for keyframe logs: a +-2 m / +-45 deg window on a blurred field (branch and bound) centring a small sharp one (exhaustive)"
    family: matcher
    factory: csm_coarse_to_fine
    args: {config: configs/csm.yaml, preset: wide, name: csm-bnb-wide}
    benchmarks: [intel, aces]
  - name: csm-bnb-odom
    description: "the CSM (0.02 m) with a +-0.5 m / +-20 deg window centred on the wheel-odometry increment"
    family: matcher
    odometry: true
    factory: csm
    args: {config: configs/csm.yaml, preset: csm-odom, name: csm-bnb-odom}
    benchmarks: [freiburg-079, intel, aces]
  - name: csm-bnb-odom-prior
    description: "csm-bnb-odom with the odometry increment as a prior in the score (Olson's p(z | x) p(x | u)): the posterior's optimum and covariance"
    family: matcher
    odometry: true
    factory: csm
    args: {config: configs/csm.yaml, preset: csm-odom-prior, name: csm-bnb-odom-prior}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: csm-bnb-odom-prior-sigma-auto
    description: "csm-bnb-odom-prior with its likelihood sigma chosen per log from the log's own scans: the one whose chained scan triplets agree best in heading"
    family: matcher
    odometry: true
    factory: csm_sigma_auto
    args: {config: configs/csm.yaml, preset: csm-odom-prior, name: csm-bnb-odom-prior-sigma-auto}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: csm-bnb-odom-prior-sim
    description: "csm-bnb-odom-prior with the odometry noise fitted to the simulated robot (configs/csm-sim.yaml, from csm fit-noise), its refinement weighing the prior"
    family: matcher
    odometry: true
    factory: csm
    args: {config: configs/csm-sim.yaml, preset: csm-odom-prior, overrides: [matcher.prior_outlier_weight=0.0, matcher.refine_with_prior=true], name: csm-bnb-odom-prior-sim}
    benchmarks: [sim, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: karto
    description: "the Karto peer (karto-scanmatcher, OpenKarto's matcher used by slam_toolbox), +-0.4 m / +-20 deg at 0.01 m"
    family: peer
    factory: karto
    args: {config: configs/csm.yaml}
    benchmarks: [sim, freiburg-079, freiburg-079-last30, hard-corridor, hard-fastturn, hard-people, hard-fov180]
  - name: karto-wide
    description: "the Karto peer for keyframe logs: +-1.6 m / +-45 deg at 0.02 m, smear deviation 0.2 m, no distance penalty"
    family: peer
    factory: karto
    args: {config: configs/csm.yaml, overrides: [karto.search_size_m=3.2, karto.coarse_angle_offset_deg=45.0, karto.resolution_m=0.02, karto.smear_deviation_m=0.2], name: karto-wide}
    benchmarks: [intel, aces]
  - name: karto-odom
    description: "the Karto peer with odometry: +-0.5 m / +-20 deg centred on the odometry increment, 0.02 m, smear deviation 0.15 m, distance penalty on"
    family: peer
    odometry: true
    factory: karto
    args: {config: configs/csm.yaml, overrides: [karto.use_odometry_prior=true, karto.search_size_m=1.0, karto.coarse_angle_offset_deg=20.0, karto.resolution_m=0.02, karto.smear_deviation_m=0.15, karto.penalize=true], name: karto-odom}
    benchmarks: [freiburg-079, intel, aces]
  - name: csm-bnb-odom-fused
    description: "csm-bnb-odom fused with the wheel-odometry increment by their covariances (baselines.fusion)"
    family: matcher
    odometry: true
    factory: csm_fused
    args: {config: configs/csm.yaml, preset: fused, name: csm-bnb-odom-fused}
    benchmarks: [freiburg-079, intel, aces]
  - name: small-gicp-icp-odom
    description: "small_gicp point-to-point ICP from the odometry increment, 0.1 m downsampling, 0.25 m correspondences, 1 thread"
    family: peer
    odometry: true
    factory: small_gicp
    args: {name: small-gicp-icp-odom, registration_type: ICP, downsampling_resolution_m: 0.1, max_correspondence_distance_m: 0.25, use_odometry_prior: true}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: small-gicp-gicp-odom
    description: "small_gicp GICP on the scan stacked at z = -0.5/0/0.5 m, from the odometry increment, 0.05 m downsampling, 0.5 m correspondences, 1 thread"
    family: peer
    odometry: true
    factory: small_gicp
    args: {name: small-gicp-gicp-odom, registration_type: GICP, downsampling_resolution_m: 0.05, max_correspondence_distance_m: 0.5, use_odometry_prior: true}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: small-gicp-icp
    description: "small_gicp point-to-point ICP as small-gicp-icp-odom, started from zero motion (no wheel odometry)"
    family: peer
    factory: small_gicp
    args: {name: small-gicp-icp, registration_type: ICP, downsampling_resolution_m: 0.1, max_correspondence_distance_m: 0.25}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: kiss-icp
    description: "KISS-ICP (scan to local map, points at z = 0) with its own constant-velocity prediction, 0.25 m voxels, 1 thread"
    family: peer
    factory: kiss_icp
    args: {name: kiss-icp, voxel_size_m: 0.25}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: kiss-icp-odom
    description: "KISS-ICP with the odometry increment as its prediction, 0.25 m voxels, 1 thread"
    family: peer
    odometry: true
    factory: kiss_icp
    args: {name: kiss-icp-odom, voxel_size_m: 0.25, use_odometry_prior: true}
    benchmarks: [freiburg-079, freiburg-079-last30, intel, aces]
  - name: zero-motion
    description: "every step estimated as no motion"
    family: floor
    factory: zero_motion
  - name: raw-odometry
    description: "the wheel-odometry increments as they are"
    family: floor
    odometry: true
    factory: raw_odometry
skip_study:
  benchmarks: [sim, freiburg-079]
  skips: [1, 2, 4, 8]
  methods: [gridnet, hybrid, csm-bnb, karto, zero-motion]
  max_steps: 300
