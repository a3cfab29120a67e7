name: avoid_circle_swap
description: Six followers on a circle of radius 4 m behind the leader each fly to the antipodal point at once, all through the centre, as fast as the envelope allows (8 m in 6 s, 2 m/s at the peak); avoidance and the safety filter on.
duration_s: 45
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
  - {id: 4, role: follower}
  - {id: 5, role: follower}
  - {id: 6, role: follower}
formation:
  initial: ring
  patterns:
    ring: {1: [-4, 0, 0], 2: [-6, 3.464, 0], 3: [-10, 3.464, 0], 4: [-12, 0, 0], 5: [-10, -3.464, 0], 6: [-6, -3.464, 0]}
    across: {1: [-12, -0, 0], 2: [-10, -3.464, 0], 3: [-6, -3.464, 0], 4: [-4, -0, 0], 5: [-6, 3.464, 0], 6: [-10, 3.464, 0]}
  changes:
    - {t_s: 15, pattern: across, transition_s: 6}
path:
  waypoints_m: [[0, 0], [200, 0]]
  cruise_speed_mps: 1.5
  start_s: 2
avoidance: {enabled: true}
criteria:
  min_separation_m: 1.0
  steady_rms_formation_error_m: 0.01
