name: avoid_crossing_off
description: Followers 1 and 2 change slots along paths that cross at 90 degrees behind the leader, at the same moment, in level flight; collision avoidance and the safety filter off (the threat).
duration_s: 60
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
formation:
  initial: echelon
  patterns:
    echelon: {1: [-4, 3, 0], 2: [-10, 3, 0]}
    crossed: {1: [-10, -3, 0], 2: [-4, -3, 0]}
  changes:
    - {t_s: 20, pattern: crossed, transition_s: 12}
path:
  waypoints_m: [[0, 0], [200, 0]]
  cruise_speed_mps: 2.0
  start_s: 2
avoidance: {enabled: false}
safety: {enabled: false}
criteria:
  min_separation_m: 1.0
  steady_rms_formation_error_m: 0.01
