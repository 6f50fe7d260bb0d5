# Slamtec RPLidar A2 (A2M8): a rotating triangulation scanner that is not
# synchronised to anything, so the first beam angle, the beam count and the
# spacing change from scan to scan (the second paper's sensor).
# 4000 samples/s at 10 Hz: 400 beams, about 0.9 deg apart.
name: rplidar-a2
description: "Slamtec RPLidar A2M8: 360 deg, 4 kHz samples, 0.15-12 m, 10 Hz"
fov_deg: 360.0
rate_hz: 10.0
samples_per_s: 4000.0
min_range_m: 0.15
max_range_m: 12.0
noise_sigma_m: 0.003        # range noise std: 3 mm + 1 % of the range
noise_sigma_per_m: 0.01
dropout_prob: 0.02          # returns lost at random
grazing_dropout_deg: 85.0   # no return from surfaces met more obliquely than this
random_phase: true
turn_start_deg: 0.0         # a scan starts and ends at the sensor's zero, straight ahead
turn_overlap_samples: 1     # ... and takes one sample past it, which overlaps its first beam
rate_jitter: 0.01           # 1 % std of the rotation rate per scan
angle_jitter_deg: 0.05      # per-sample angle irregularity
