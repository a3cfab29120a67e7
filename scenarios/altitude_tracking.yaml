name: altitude_tracking
description: >
  Fixed-point altitude tracking (the study's altitude table): the square formation hovers
  over one point while the leader climbs and descends at given rates to given altitudes,
  holding each for 10 s.
duration_s: 125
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
  waypoints_m: [[0, 0]]
altitude:
  initial_m: 10
  accel_mps2: 0.5
  start_s: 5
  segments:
    - {climb_to_m: 20, rate_mps: 1.0}
    - {hold_s: 10}
    - {climb_to_m: 30, rate_mps: 2.0}
    - {hold_s: 10}
    - {climb_to_m: 15, rate_mps: 1.5}
    - {hold_s: 10}
    - {climb_to_m: 10, rate_mps: 0.5}
    - {hold_s: 10}
criteria:
  steady_rms_formation_error_m: 0.01
  max_formation_error_m: 0.1
  max_level_altitude_error_m: 0.01
  max_altitude_error_m: 0.1
  min_separation_m: 1.0
