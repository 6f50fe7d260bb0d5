# gridwarp.yaml's network trained on, with half the pairs that do not start at zero motion drawn with scan 2's
# grids moved by up to 1.2 m in x and y and turned by any heading (gridodom.models.gridwarp.draw_starts,
# train.warp_move_share): a keyframe search warps scan 2's maps by starts a metre and 70 deg away, and CNN maps
# moved so far are not the maps of a moved scan (results/cost/README.md). The data as at the top of
# gridnet-universal.yaml, then
#   python -m gridodom.train --config configs/gridwarp.yaml
#   python -m gridodom.train --config configs/gridwarp-move.yaml
grid: {size_cells: 224, span_m: 15.0, robot_radius_m: 0.2}
model:
  name: gridwarp
  encoder: grid-context
  encoder_args: {context_span_m: 45.0}
  args: {spans_m: [15.0, 45.0], channels: [8, 16, 32, 32, 128], context_channels: [4, 8, 16], warp_after: 3,
         fuse: [12, 4]}
data:
  root: data/sim-universal
  build_default: false
  max_gap_frames: 3
  max_dist_m: 0.5
  max_angle_deg: 10.0
  weight: 1.0
  mix:
    - {root: data/sim-universal, weight: 0.75, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
    - {root: data/sim-sick, weight: 0.75}
    - {root: data/sim-sick, weight: 0.5, max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
    - {root: data/sim-default, weight: 0.5}
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train]}
    - {root: data/labels/freiburg-079-cut, weight: 0.75, splits: [train], max_gap_frames: 40, max_dist_m: 2.0, max_angle_deg: 90.0, redraw_prob: 1.0}
augment:
  redraw_prob: 0.5
  redraw_m: 0.3
  redraw_deg: 12.0
train:
  name: gridwarp-move
  init_from: runs/gridwarp  # configs/gridwarp.yaml's network, trained first
  warp_move_share: 0.5
  epochs: 6
  pairs_per_epoch: 24000  # 144,000 pairs
  lr: 0.0005
  warmup_steps: 300
  eval_test: false
