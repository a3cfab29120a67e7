name: avoid_crossing_bursty30
description: "Followers 1 and 2 change slots along paths that cross at 90 degrees behind the leader, at the same moment, in level flight; collision avoidance on; 30 % bursty loss (Gilbert-Elliott, mean burst 5 samples) on every link."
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
avoidance: {enabled: true}
network:
  bursty: {loss: 0.3, mean_burst: 5}
criteria:
  min_separation_m: 1.0
  steady_rms_formation_error_m: 0.02
