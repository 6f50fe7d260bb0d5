# The shipped network's third stage (gridodom/weights/gridnet-universal.pt 16:20-18:00 on 2026-12-17, issue #12; the
# fourth, configs/gridnet-universal-context.yaml, starts from it): the
# second stage (configs/gridnet-universal-more.yaml) fine-tuned on re-drawn pairs, the pairs its refinement passes
# see: scan 1 mapped by an estimate off the label by a residual, the label that residual (gridodom.pairs). Half of
# the 10 Hz pairs are re-drawn; pairs up to 40 frames / 2 m / 90 deg apart (in the simulator and in the CSM labels
# of freiburg-079's first 60 %) are trained only re-drawn, so their targets stay inside the 10 Hz envelope while
# the network learns how scans a metre and tens of degrees apart look: without it, passes started at the true
# keyframe step walk away from it. No reference pose of a real log, nothing of intel, aces or freiburg-079's
# last 30 %. Data: as configs/gridnet-universal.yaml. After its two stages (150,000 pairs; its time and
# figures: results/universal-network):
#   python -m gridodom.train --config configs/gridnet-universal-redraw.yaml
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
data:
  root: data/sim-universal  # random scanners; its val split (worlds of their own) validates
  build_default: false
  max_gap_frames: 3  # 10 Hz steps, half of them re-drawn (augment.redraw_prob)
  max_dist_m: 0.5
  max_angle_deg: 10.0
  weight: 1.0
  mix:
    - {root: data/sim-universal, weight: 0.75, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
    - {root: data/sim-sick, weight: 0.75}  # SICK 180 deg, 0.5 deg, 10 Hz
    - {root: data/sim-sick, weight: 0.5, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
    - {root: data/sim-default, weight: 0.5}  # RPLidar-like 360 deg
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train]}  # CSM labels of freiburg-079's first 60 %
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train], max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3  # residuals s * U(-0.3, 0.3) m, s * U(-12, 12) deg, s ~ U(0, 1): median 5.6 cm / 2.2 deg
  redraw_deg: 12.0
train:
  name: gridnet-universal-redraw
  init_from: runs/gridnet-universal-more  # the shipped weights and their target scaling
  epochs: 6
  pairs_per_epoch: 25000  # 150,000 pairs
  lr: 0.0003
  warmup_steps: 100
