name: avoid_square_swap
description: Four followers on a square around the leader each fly to the opposite corner at once, all through the leader's position (8.5 m in 12 s); avoidance and the safety filter on.
duration_s: 50
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
  - {id: 4, role: follower}
formation:
  initial: box
  patterns:
    box: {1: [3, 3, 0], 2: [3, -3, 0], 3: [-3, -3, 0], 4: [-3, 3, 0]}
    opposite: {1: [-3, -3, 0], 2: [-3, 3, 0], 3: [3, 3, 0], 4: [3, -3, 0]}
  changes:
    - {t_s: 15, pattern: opposite, transition_s: 12}
path:
  waypoints_m: [[0, 0], [200, 0]]
  cruise_speed_mps: 2.0
  start_s: 2
avoidance: {enabled: true}
criteria:
  min_separation_m: 1.0
  steady_rms_formation_error_m: 0.01
