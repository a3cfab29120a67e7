name: avoid_turn_off
description: Followers 1 and 2 exchange slots head-on while the formation flies a 90-degree turn; collision avoidance and the safety filter off (the threat).
duration_s: 70
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
formation:
  initial: pair
  patterns:
    pair: {1: [-4, 3, 0], 2: [-4, -3, 0]}
    swapped: {1: [-4, -3, 0], 2: [-4, 3, 0]}
  changes:
    - {t_s: 24, pattern: swapped, transition_s: 12}
path:
  waypoints_m: [[0, 0], [60, 0], [60, 100]]
  cruise_speed_mps: 2.0
  start_s: 2
avoidance: {enabled: false}
safety: {enabled: false}
criteria:
  min_separation_m: 1.0
  steady_rms_formation_error_m: 0.01
