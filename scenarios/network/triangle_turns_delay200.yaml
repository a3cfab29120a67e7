name: triangle_turns_delay200
description: "Level flight, triangle formation (leader + 2 followers), path with 90-degree turns; 200 ms one-way delay with 20 ms uniform jitter on every link."
duration_s: 110
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
formation:
  initial: triangle
  patterns:
    triangle: {1: [-3, 3, 0], 2: [-3, -3, 0]}
path:
  waypoints_m: [[0, 0], [50, 0], [50, 50], [100, 50], [100, 0]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 2
altitude:
  initial_m: 10
network:
  delay_ms: 200
  jitter_ms: 20
criteria:
  steady_rms_formation_error_m: 0.02
  max_turn_formation_error_m: 0.2
  max_level_altitude_error_m: 0.02
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
