# The shipped network (gridodom/weights/gridnet-universal.pt, loaded by `--checkpoint pretrained` and
# Odometer.from_pretrained()): gridnet for real robots' 10 Hz streams with any 2D scanner. Trained on the
# simulator with three kinds of scanner (RPLidar-like 360 deg, SICK 180 deg, and a random scanner per
# trajectory: 180-360 deg, 180-2000 beams, 5-80 m, in apartments, offices and corridor-loop buildings)
# and on CSM labels of the first 60 % of freiburg-079 made from its scans alone (gridodom.label: no
# reference pose of a real log is read). It never saw intel or aces, nor the last 30 % of freiburg-079,
# so its figures there are held out. At 10 Hz the shipped coarse network's 2 passes bring each pair near, then
# it runs 1 pass of its own (each pass on scan 2 re-drawn through the answer so far), and keyframe matches alike;
# on keyframe logs (steps of ~1 m / 20-80 deg, outside its 10 Hz envelope) it searches from several starts
# (gridodom.odometry's KEYFRAME_SEARCH), and the hybrid sends the pairs whose small window fails or scores poorly
# to the wide matcher.
# Data (each in seconds to a few minutes):
#   python -m data_tools.simulate --config configs/sim.yaml --out data/sim-default
#   python -m data_tools.simulate --config configs/sim.yaml --out data/sim-sick --set sensor.profile=sick-lms200 \
#       --set sensor.rate_hz=10 --set sensor.angular_step_deg=0.5
#   python -m data_tools.simulate --config configs/sim-universal.yaml --out data/sim-universal
#   python -m data_tools.carmen data/logs/freiburg-079-corrected.log.gz --out data/carmen/freiburg-079-cut \
#       --name freiburg-079 --cut 0.6,0.1,0.3
#   python -m gridodom.label data/carmen/freiburg-079-cut --out data/labels/freiburg-079-cut --split train,val
# then (the second stage trains 100,000 more pairs at a lower learning rate, the third 150,000 on re-drawn pairs
# as refinement passes see them, the fourth 125,000 with context grids of 45 m added to its input; times in
# results/universal-network):
#   python -m gridodom.train --config configs/gridnet-universal.yaml
#   python -m gridodom.train --config configs/gridnet-universal-more.yaml
#   python -m gridodom.train --config configs/gridnet-universal-redraw.yaml
#   python -m gridodom.train --config configs/gridnet-universal-context.yaml
#   python -m gridodom.export --checkpoint runs/gridnet-universal-context --release gridodom/weights/gridnet-universal.pt \
#       --passes 1 --keyframe-m 1.0 --keyframe-passes 1 --keyframe-fuse 4.0 --proposer pretrained-coarse \
#       --proposer-passes 2 --proposer-keyframe-passes 2
#   (since 2026-12-25: the shipped coarse network runs each pair's first 2 passes and each keyframe match's
#   first 2, this one 1 of each; until then 3 passes and keyframe matches of 2, no proposer: results/cost)
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
data:
  root: data/sim-universal  # random scanners; its val split (worlds of their own) validates
  build_default: false
  max_gap_frames: 3  # 10 Hz steps: the envelope where the network is accurate ...
  max_dist_m: 0.5
  max_angle_deg: 10.0
  weight: 1.0
  mix:
    - {root: data/sim-universal, weight: 0.5, max_gap_frames: 10, max_dist_m: 1.0, max_angle_deg: 30.0}  # ... and wider
    - {root: data/sim-sick, weight: 1.0}  # SICK 180 deg, 0.5 deg, 10 Hz
    - {root: data/sim-default, weight: 1.0}  # RPLidar-like 360 deg
    - {root: data/labels/freiburg-079-cut, weight: 1.0, splits: [train]}  # CSM labels of freiburg-079's first 60 %
train:
  name: gridnet-universal
  epochs: 6
  pairs_per_epoch: 25000  # 150,000 pairs
