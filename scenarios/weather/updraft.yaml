name: updraft
description: Square formation through 90-degree turns in a steady 0.5 m/s updraft, perfect sensing; the altitude loop's integral action must remove the offset.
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
  start_s: 2
atmosphere:
  wind_mps: [0, 0, 0.5]
criteria:
  max_level_altitude_error_m: 0.005
  steady_rms_formation_error_m: 0.01
  max_turn_formation_error_m: 0.1
  min_separation_m: 1.0
