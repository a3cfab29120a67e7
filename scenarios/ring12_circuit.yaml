name: ring12_circuit
description: A larger swarm, leader + 11 followers in two rings (5 at 4 m, 6 at 8 m), on the closed circuit.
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
formation:
  initial: rings
  patterns:
    rings:
      1: [3.236, 2.351, 0]
      2: [-1.236, 3.804, 0]
      3: [-4.000, 0.000, 0]
      4: [-1.236, -3.804, 0]
      5: [3.236, -2.351, 0]
      6: [6.928, 4.000, 0]
      7: [0.000, 8.000, 0]
      8: [-6.928, 4.000, 0]
      9: [-6.928, -4.000, 0]
      10: [-0.000, -8.000, 0]
      11: [6.928, -4.000, 0]
path:
  waypoints_m: [[0, 0], [100, 0], [100, 80], [0, 80], [0, 0]]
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
