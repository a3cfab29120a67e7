name: square_fixed_leader
description: >
  The square formation with a fixed leader (no re-election): the case in which DDS
  Security's permissions let only vehicle 0 publish references and mission commands
  (skein keys; docs/security.md). The secure integration tests fly it.
duration_s: 40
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
  waypoints_m: [[0, 0], [60, 0]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 2
altitude:
  initial_m: 10
controller:
  election: false
criteria:
  steady_rms_formation_error_m: 0.01
  max_level_altitude_error_m: 0.01
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
