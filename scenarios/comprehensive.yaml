name: comprehensive
description: >
  The comprehensive maneuver: take-off and climb to 10 m, level legs with 90-degree turns,
  a formation change (square to triangle), two laps of an upward helix (radius 10 m,
  climbing 15 m), a change back to the square, a last leg and the descent.
duration_s: 262
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 0]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
formation:
  initial: square
  patterns:
    square: {1: [-3, 3, 0], 2: [-3, -3, 0], 3: [-6, 0, 0]}
    triangle: {1: [-3, 3, 0], 2: [-3, -3, 0], 3: [-3, 0, 0]}
  changes:
    - {t_s: 50, pattern: triangle, transition_s: 5}
    - {t_s: 185, pattern: square, transition_s: 5}
path:
  # The helix: a 20 m square of waypoints each rounded with a 10 m radius is a circle.
  waypoints_m: [[0, 0], [80, 0], [80, 60],
                [20, 60, 10], [20, 40, 10], [40, 40, 10], [40, 60, 10],
                [20, 60, 10], [20, 40, 10], [40, 40, 10], [40, 60, 10],
                [0, 60], [0, 10]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 15
altitude:
  initial_m: 0
  accel_mps2: 0.5
  segments:
    - {climb_to_m: 10, rate_mps: 1.0}
    - {hold_s: 96.4}
    - {climb_to_m: 25, rate_mps: 0.25}
    - {hold_s: 49.7}
    - {climb_to_m: 0.5, rate_mps: 1.0}
    - {hold_s: 12}
criteria:
  steady_rms_formation_error_m: 0.01
  max_turn_formation_error_m: 0.2
  max_formation_error_m: 0.25
  max_level_altitude_error_m: 0.01
  max_altitude_error_m: 0.1
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
  max_settling_time_s: 12
