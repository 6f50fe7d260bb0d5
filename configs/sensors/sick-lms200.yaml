# SICK LMS200: a 180 deg time-of-flight scanner with fixed beam angles
# (1 deg; 0.5 deg with --set sensor.angular_step_deg=0.5), as in the CARMEN
# logs. 80 m range in cm mode, systematic error about 1 cm.
name: sick-lms200
description: "SICK LMS200: 180 deg, 1 deg (or 0.5 deg), 80 m, ~1 cm noise"
fov_deg: 180.0
rate_hz: 37.5
angular_step_deg: 1.0
min_range_m: 0.1
max_range_m: 80.0
noise_sigma_m: 0.01
noise_sigma_per_m: 0.0
dropout_prob: 0.005
grazing_dropout_deg: 85.0
random_phase: false
rate_jitter: 0.0
angle_jitter_deg: 0.0
