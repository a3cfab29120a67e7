name: avoid_four_swap_off
description: Four followers on a square behind the leader all move to the opposite corner at once, through the centre; collision avoidance and the safety filter off (the threat).
duration_s: 60
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
  - {id: 4, role: follower}
formation:
  initial: box
  patterns:
    box: {1: [-4, 3, 0], 2: [-4, -3, 0], 3: [-10, -3, 0], 4: [-10, 3, 0]}
    opposite: {1: [-10, -3, 0], 2: [-10, 3, 0], 3: [-4, 3, 0], 4: [-4, -3, 0]}
  changes:
    - {t_s: 20, pattern: opposite, transition_s: 12}
path:
  waypoints_m: [[0, 0], [200, 0]]
  cruise_speed_mps: 2.0
  start_s: 2
avoidance: {enabled: false}
safety: {enabled: false}
criteria:
  min_separation_m: 1.0
  steady_rms_formation_error_m: 0.01
