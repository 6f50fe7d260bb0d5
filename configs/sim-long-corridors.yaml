# Long, sparse corridor loops (issue #12): the building world made large and
# bare, as many real keyframe logs are. A loop of 120-260 m round an inner
# block, corridors 1.8-3.5 m wide, rooms 5-12 m wide with nearly every door shut
# (a shut door is flush with the wall), hardly any clutter. Along such a corridor the
# 15 m grid often holds two parallel walls only; the doors and the corridor's
# end that fix the step lie farther ahead. Scanners: 180-360 deg, 180-1000
# beams, 20-80 m (long range is what makes the far features visible). 10 Hz;
# keyframe pairs come from the trainer's frame gaps.
#   python -m data_tools.simulate --config configs/sim-long-corridors.yaml --out data/sim-long-corridors
seed: 2026
dataset:
  name: longcorridors
  description: "long sparse corridor loops (120-260 m), few open doors and hardly any clutter, a random long-range scanner per trajectory, 10 Hz"
  train: {trajectories: 16, scans: [900, 1200]}
  val: {trajectories: 5, scans: [900, 1200]}
  test: {trajectories: 5, scans: [900, 1200]}
world:
  kinds: [building]
  people_share: 0.1
  people_count: [1, 3]
  glass_return_deg: 5.0
  building:
    perimeter_m: [120.0, 260.0]
    corridor_width_m: [1.8, 3.5]
    aspect: [0.25, 1.0]
    room_width_m: [5.0, 12.0]
    open_door_prob: 0.1
    glass_front_prob: 0.05
    clutter_per_10m: [0.0, 0.5]
trajectory:
  min_speed_mps: 0.4
  max_speed_mps: 1.2
  max_yaw_rate_dps: 90.0
  min_goal_distance_m: 10.0
  route_goal_share: 0.9
sensor:
  profile: sick-lms200
  rate_hz: 10.0
  randomise:
    enabled: true
    fov_deg: [180.0, 360.0]
    fov_centre_deg: [-30.0, 30.0]
    beams: [180, 1000]
    max_range_m: [20.0, 80.0]
    noise_sigma_m: [0.005, 0.03]
    dropout_prob: [0.0, 0.03]
    rotating_share: 0.3
    no_return: ["nan", "zero", "max_range", "inf"]
robot:
  profile: default
