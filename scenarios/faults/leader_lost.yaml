name: leader_lost
description: "Square formation through 90-degree turns; the leader is lost at t = 16 s (on the first straight leg): follower 1 takes the lead (term 2) and completes the mission."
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
altitude:
  initial_m: 10
faults:
  - {t_s: 16, lose: 0}        # the leader's process is killed
criteria:
  max_vehicles_lost: 1
  max_leader_handover_s: 2
  max_settling_time_s: 15
  steady_rms_formation_error_m: 0.01
  max_turn_formation_error_m: 0.1
  max_level_altitude_error_m: 0.01
  min_separation_m: 1.0
  max_waypoint_miss_m: 0.5
