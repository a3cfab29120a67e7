#!/usr/bin/env bash
# A lockstep distributed run (one process per vehicle over DDS) writes exactly the CSV of
# `skein sim`: the square formation, the 12-vehicle two-ring swarm, and the four-follower
# swap through the centre and the four-follower swap through the leader, with collision
# avoidance and the safety filter at work (every vehicle reads every other), and
# the square formation under the scenario network model (200 ms delay with 20 ms jitter;
# 30 % bursty loss): the receiving agents hold each sample until the model delivers it.
# Also the 12 vehicles in the O(1) reference mode, a lone leader, and the radio profile
# (network/square_turns_radio: the trajectory carried as knots, compact states, the send
# periods), and the same on the model's 500 kbit/s shared channel (square_turns_radio500).
source "$(dirname "$0")/lib.sh"
for case in square_turns:0 ring12_circuit:1 avoidance/four_swap:2 avoidance/square_swap:3 network/square_turns_delay200:17 \
            network/square_turns_bursty30:18 network/square_turns_radio:16 network/square_turns_radio500:16; do
  s=${case%:*}
  domain=$(skein_domain ${case#*:})
  "$BIN/skein" sim "$SRC/scenarios/$s.yaml" --out "$WORK/sim-$s" -q || fail "$s: skein sim failed"
  start=$(date +%s.%N)
  "$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode lockstep --domain $domain --out "$WORK/run-$s" -q \
    || fail "$s: skein run exited $? (logs: $WORK/run-$s/logs)"
  took=$(python3 -c "import time; print(round(time.time() - $start, 1))")
  cmp "$WORK/sim-$s/timeseries.csv" "$WORK/run-$s/timeseries.csv" \
    || fail "$s: distributed CSV differs from skein sim"
  rows=$(($(wc -l < "$WORK/run-$s/timeseries.csv") - 1))
  [ "$rows" -gt 1000 ] || fail "$s: only $rows rows"
  [ "$(json "$WORK/run-$s/summary.json" 'd["pass"]')" = True ] || fail "$s: criteria failed"
  [ -z "$(survivors $domain)" ] || fail "$s: processes left behind"
  pass "$s: $rows rows identical to skein sim (${took} s wall)"
done
# A takeover under the model: a partition cuts the leader off for 4 s under 200 ms +- 20 ms,
# follower 1 takes the lead and the old leader steps down when it heals. Each follower
# reads the reference of the leader of its own view, in both (link/bus.hpp).
sed -e 's/^duration_s: .*/duration_s: 30/' -e '/max_waypoint_miss_m/d' \
    -e 's/^criteria:/network:\n  delay_ms: 200\n  jitter_ms: 20\n  partitions:\n    - {start_s: 10, end_s: 14, a: [0], b: [1, 2, 3]}\ncriteria:/' \
    "$SRC/scenarios/square_straight.yaml" > "$WORK/takeover.yaml"
domain=$(skein_domain 12)
"$BIN/skein" sim "$WORK/takeover.yaml" --out "$WORK/sim-takeover" -q || true
"$BIN/skein" run "$WORK/takeover.yaml" --mode lockstep --domain $domain --out "$WORK/run-takeover" -q || true
grep -q "took the lead with term 2" "$WORK/run-takeover/logs/agent-1.log" || fail "takeover: vehicle 1 did not take the lead"
grep -q "stepped down" "$WORK/run-takeover/logs/agent-0.log" || fail "takeover: the old leader did not step down"
cmp "$WORK/sim-takeover/timeseries.csv" "$WORK/run-takeover/timeseries.csv" \
  || fail "takeover: the distributed CSV differs from skein sim"
[ -z "$(survivors $domain)" ] || fail "takeover: processes left behind"
pass "a takeover under the network model: lockstep identical to skein sim"
# The O(1) reference mode (controller.reference_mode: trajectory): the leader publishes its
# trajectory once a step and each follower makes its own reference; the 12-vehicle flight
# writes exactly the CSV of the per-follower mode in skein sim.
s=ring12_circuit
{ cat "$SRC/scenarios/$s.yaml"; printf 'controller:\n  reference_mode: trajectory\n'; } > "$WORK/traj.yaml"
domain=$(skein_domain 11)
"$BIN/skein" run "$WORK/traj.yaml" --mode lockstep --domain $domain --out "$WORK/run-traj" -q \
  || fail "trajectory mode: skein run exited $? (logs: $WORK/run-traj/logs)"
cmp "$WORK/sim-$s/timeseries.csv" "$WORK/run-traj/timeseries.csv" \
  || fail "trajectory mode: the distributed CSV differs from the per-follower skein sim"
grep -q "skein_traj" "$WORK/run-traj/summary.json" || fail "trajectory mode: the monitor saw no trajectories"
[ -z "$(survivors $domain)" ] || fail "trajectory mode: processes left behind"
pass "reference_mode trajectory: $s distributed equals the per-follower skein sim"
# A lone leader (one vehicle and the monitor): nobody can lead it, so it holds no reader
# for references of its own, and the swarm starts (it once waited for one forever).
cat > "$WORK/solo.yaml" <<'EOF'
name: solo
description: One vehicle with its monitor.
duration_s: 20
vehicles:
  - {id: 0, role: leader, position_m: [0, 0, 10]}
path:
  waypoints_m: [[0, 0], [100, 0]]
  cruise_speed_mps: 2.0
  accel_mps2: 0.5
  start_s: 2
altitude:
  initial_m: 10
EOF
"$BIN/skein" sim "$WORK/solo.yaml" --out "$WORK/sim-solo" -q || fail "solo: skein sim failed"
"$BIN/skein" run "$WORK/solo.yaml" --mode lockstep --domain "$(skein_domain 11)" --out "$WORK/run-solo" -q --presence-timeout 20 \
  || fail "solo: skein run exited $? ($(tail -n 2 "$WORK/run-solo/logs/agent-0.log"))"
cmp "$WORK/sim-solo/timeseries.csv" "$WORK/run-solo/timeseries.csv" || fail "solo: the distributed CSV differs from skein sim"
pass "a lone leader flies distributed, identical to skein sim"
