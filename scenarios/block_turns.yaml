name: block_turns
description: >-
  A 2 x 3 block at 1.2 m spacing (the safety filter's radius is 1 m) on a path with four
  90-degree turns. Closer than the filter's rest spacing with stale links, it flies as
  without the filter because every vehicle publishes the plan it holds (docs/avoidance.md,
  Plans).
duration_s: 140
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
  - {id: 4, role: follower}
  - {id: 5, role: follower}
formation:
  initial: block
  patterns:
    block: {1: [0, 1.2, 0], 2: [0, -1.2, 0], 3: [-1.2, 1.2, 0], 4: [-1.2, 0, 0], 5: [-1.2, -1.2, 0]}
path:
  waypoints_m: [[0, 0], [50, 0], [50, 50], [100, 50], [100, 0], [50, 0]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 2
altitude:
  initial_m: 10
criteria:
  steady_rms_formation_error_m: 0.01
  max_turn_formation_error_m: 0.1
  max_level_altitude_error_m: 0.01
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
