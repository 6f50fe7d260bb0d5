# Hokuyo UTM-30LX: 270 deg, 0.25 deg (1081 beams), 0.1-30 m, 40 Hz,
# accuracy about +-30 mm.
name: hokuyo-utm30lx
description: "Hokuyo UTM-30LX: 270 deg, 0.25 deg, 0.1-30 m, 40 Hz"
fov_deg: 270.0
rate_hz: 40.0
angular_step_deg: 0.25
min_range_m: 0.1
max_range_m: 30.0
noise_sigma_m: 0.01
noise_sigma_per_m: 0.001
dropout_prob: 0.005
grazing_dropout_deg: 85.0
random_phase: false
rate_jitter: 0.0
angle_jitter_deg: 0.0
