# Written by python -m baselines.csm fit-noise --data data/sim-default --split val --config configs/csm.yaml --out configs/csm-sim.yaml
# matcher.odometry_noise: fitted on the reference poses of 1522 steps of that split; the rest as the config given
matcher:
  method: bnb
  resolution_m: 0.02
  linear_window_m: 0.4
  angular_window_deg: 20.0
  angular_step_deg: 0.0
  bnb_depth: 0
  bnb_angular_levels: -1
  sigma_m: 0.015
  kernel_cutoff_sigmas: 3.0
  segment_max_gap_m: 0.25
  min_range_m: 0.0
  max_range_m: 0.0
  voxel_m: 0.0
  beam_stride: 1
  refine: true
  min_points: 20
  min_score_ratio: 0.1
  covariance_beta: 0.1
  covariance_scale: 2.87
  covariance_floor_m: 0.0136
  covariance_floor_deg: 0.373
  covariance_truncation: 0.001
  covariance_max_candidates: 200000
  covariance_search: window
  use_odometry_prior: false
  score_prior: none
  prior_points_per_nat: 0.0
  odometry_noise:
    trans_floor_m: 0.0001
    trans_per_m: 0.01174582329477328
    rot_floor_deg: 0.001
    rot_per_deg: 0.017709136012436958
    rot_deg_per_m: 0.5477225575051662
  velocity_noise:
    trans_floor_m: 0.3
    trans_per_m: 0.3
    rot_floor_deg: 10.0
    rot_per_deg: 0.3
    rot_deg_per_m: 0.0
  prior_outlier_weight: 0.0
  refine_with_prior: false
karto:
  resolution_m: 0.01
  search_size_m: 0.8
  smear_deviation_m: 0.03
  coarse_angle_offset_deg: 20.0
  coarse_angle_resolution_deg: 2.0
  fine_angle_resolution_deg: 0.2
  range_threshold_m: 40.0
  penalize: false
  refine: true
  distance_variance_penalty: 0.5
  angle_variance_penalty_deg: 20.0
  minimum_distance_penalty: 1.0
  minimum_angle_penalty: 0.9
  use_response_expansion: true
  min_response: 0.05
  use_odometry_prior: false
