# Experiment (issue #12), not shipped: the shipped network's third stage trained on, its keyframe-spaced pairs
# re-drawn with residuals up to 0.7 m / 30 deg (s * U(-b, b), s ~ U(0, 1)) instead of 0.3 m / 12 deg, so that
# passes from zero motion reach a keyframe step without the search from several starts. Its 10 Hz pairs as the
# third stage's. Run after configs/gridnet-universal-redraw.yaml:
#   python -m gridodom.train --config configs/gridnet-universal-reach.yaml
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
data:
  root: data/sim-universal  # random scanners; its val split (worlds of their own) validates
  build_default: false
  max_gap_frames: 3  # 10 Hz steps, half of them re-drawn (augment.redraw_prob)
  max_dist_m: 0.5
  max_angle_deg: 10.0
  weight: 1.0
  mix:
    - {root: data/sim-universal, weight: 0.75, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0, redraw_m: 0.7, redraw_deg: 30.0}
    - {root: data/sim-sick, weight: 0.75}  # SICK 180 deg, 0.5 deg, 10 Hz
    - {root: data/sim-sick, weight: 0.5, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0, redraw_m: 0.7, redraw_deg: 30.0}
    - {root: data/sim-default, weight: 0.5}  # RPLidar-like 360 deg
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train]}  # CSM labels of freiburg-079's first 60 %
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train], max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0, redraw_m: 0.7, redraw_deg: 30.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3  # residuals s * U(-0.3, 0.3) m, s * U(-12, 12) deg, s ~ U(0, 1): median 5.6 cm / 2.2 deg
  redraw_deg: 12.0
train:
  name: gridnet-universal-reach
  init_from: runs/gridnet-universal-redraw  # the shipped weights (third stage) and their target scaling
  epochs: 4
  pairs_per_epoch: 25000  # 100,000 pairs
  lr: 0.0002
  warmup_steps: 100
