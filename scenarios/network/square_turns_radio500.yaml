name: square_turns_radio500
description: >
  square_turns_radio on the network model's shared channel (docs/network.md, "A channel of
  finite capacity"): 500 kbit/s for every sample, sent once for all (multicast), 64 kB of
  queue, then 20 ms +- 5 ms; the model's twin of it_radio's flight through skein-netem
  --rate-kbps 500 on real packets. skein sim and lockstep apply the send periods.
duration_s: 110
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
formation:
  initial: square
  patterns:
    square: {1: [-3, 3, 0], 2: [-3, -3, 0], 3: [-6, 0, 0]}
path:
  waypoints_m: [[0, 0], [50, 0], [50, 50], [100, 50], [100, 0]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 2
altitude:
  initial_m: 10
controller:
  reference_mode: trajectory
  reference_knot_steps: 5
dds:
  reference_period_steps: 10
  state_period_steps: 4
  compact_states: true
criteria:
  steady_rms_formation_error_m: 0.01
  max_turn_formation_error_m: 0.1
  max_level_altitude_error_m: 0.01
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
network:
  delay_ms: 20
  jitter_ms: 5
  rate_kbps: 500
  queue_kb: 64
  delivery: multicast
