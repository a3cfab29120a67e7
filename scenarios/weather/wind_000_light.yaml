name: wind_000_light
description: Square formation through 90-degree turns in 5 m/s of wind towards 0 deg, light Dryden turbulence, GNSS-like 2 cm position noise; avoidance on.
duration_s: 110
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
  - {id: 1, role: follower}
  - {id: 2, role: follower}
  - {id: 3, role: follower}
formation:
  initial: square
  patterns:
    square: {1: [-3, 3, 0], 2: [-3, -3, 0], 3: [-6, 0, 0]}
path:
  waypoints_m: [[0, 0], [50, 0], [50, 50], [100, 50], [100, 0]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 2
controller: {tilt_limit_deg: 40}
atmosphere:
  wind_mps: [5.0000, 0.0000, 0]   # 5 m/s towards 0 deg
  turbulence: light
  seed: 1
sensors:
  gnss: {rate_hz: 10, sigma_horizontal_m: 0.02, sigma_vertical_m: 0.02, sigma_velocity_mps: 0.05}
avoidance: {enabled: true}
criteria:
  steady_rms_formation_error_m: 0.15
  max_turn_formation_error_m: 0.6
  rms_altitude_error_m: 0.10
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
