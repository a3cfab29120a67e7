name: wind_090_moderate
description: "As wind_090_light in moderate Dryden turbulence: the formation must keep its separation (the errors are reported)."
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
controller: {tilt_limit_deg: 45}
atmosphere:
  wind_mps: [0.0000, 5.0000, 0]   # 5 m/s towards 90 deg
  turbulence: moderate
  seed: 91
sensors:
  gnss: {rate_hz: 10, sigma_horizontal_m: 0.02, sigma_vertical_m: 0.02, sigma_velocity_mps: 0.05}
avoidance: {enabled: true}
criteria:
  min_separation_m: 1.0
