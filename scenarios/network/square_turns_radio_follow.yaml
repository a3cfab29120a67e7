name: square_turns_radio_follow
description: >
  square_turns_radio with states offered every control step: more than a 500 kbit/s
  channel carries (4 x 320 B x 50 a second: 512 kbit/s, 573 with the trajectories). In real time
  each vehicle's state send period follows the channel (dds.max_state_period_steps): doubled
  when its neighbours' states come lost or late, shortened a step at a time when they come
  clear again (docs/network.md, "A send rate that follows the channel"). skein sim and
  lockstep send every step. Fly it with --multicast inside a network namespace, through
  skein-netem --rate-kbps 500 (scripts/radio_channel.sh --scenario).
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
  state_period_steps: 1
  max_state_period_steps: 8
  compact_states: true
criteria:
  steady_rms_formation_error_m: 0.01
  max_turn_formation_error_m: 0.1
  max_level_altitude_error_m: 0.01
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
