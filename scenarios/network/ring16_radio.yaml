name: ring16_radio
description: >
  Sixteen vehicles on one narrow shared radio channel (docs/network.md, "A channel of finite
  capacity"): a leader and 15 followers in two rings (5 at 4 m, 10 at 8 m) on
  ring12_circuit's closed circuit, with square_turns_radio's keys: the leader's trajectory
  once for every follower as knots every 5 samples, sent every 10 control steps in real
  time, every state every 4 steps in single precision, each at once on a change. Fly it
  with --multicast inside a network namespace, through skein-netem --rate-kbps 2000
  (scripts/radio_channel.sh --scenario).
duration_s: 230
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
  - {id: 4, role: follower}
  - {id: 5, role: follower}
  - {id: 6, role: follower}
  - {id: 7, role: follower}
  - {id: 8, role: follower}
  - {id: 9, role: follower}
  - {id: 10, role: follower}
  - {id: 11, role: follower}
  - {id: 12, role: follower}
  - {id: 13, role: follower}
  - {id: 14, role: follower}
  - {id: 15, role: follower}
formation:
  initial: rings
  patterns:
    rings:
      1: [3.236, 2.351, 0]
      2: [-1.236, 3.804, 0]
      3: [-4.000, 0.000, 0]
      4: [-1.236, -3.804, 0]
      5: [3.236, -2.351, 0]
      6: [8.000, 0.000, 0]
      7: [6.472, 4.702, 0]
      8: [2.472, 7.608, 0]
      9: [-2.472, 7.608, 0]
      10: [-6.472, 4.702, 0]
      11: [-8.000, 0.000, 0]
      12: [-6.472, -4.702, 0]
      13: [-2.472, -7.608, 0]
      14: [2.472, -7.608, 0]
      15: [6.472, -4.702, 0]
path:
  waypoints_m: [[0, 0], [100, 0], [100, 80], [0, 80], [0, 0]]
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
