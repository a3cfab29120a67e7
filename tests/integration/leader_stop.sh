#!/usr/bin/env bash
# Stopping the leader (SIGINT, as Ctrl-C in its terminal) stops the whole swarm: the leader
# publishes the stop command, every follower and the monitor stop within a second, the
# monitor writes what it recorded, and every process exits 130.
source "$(dirname "$0")/lib.sh"
s="$SRC/scenarios/square_straight.yaml"
common=(--scenario "$s" --mode realtime --domain "$(skein_domain 12)")
"$BIN/skein-monitor" "${common[@]}" --out "$WORK/out" -q > "$WORK/monitor.log" 2>&1 & PIDS+=($!); mon=$!
for id in 1 2 3; do
  "$BIN/skein-agent" "${common[@]}" --id $id -q > "$WORK/a$id.log" 2>&1 & PIDS+=($!); eval "f$id=$!"
done
"$BIN/skein-agent" "${common[@]}" --id 0 --wait-monitors 1 -q > "$WORK/a0.log" 2>&1 & PIDS+=($!); leader=$!
for _ in $(seq 100); do
  [ -f "$WORK/out/link.csv" ] && [ "$(wc -l < "$WORK/out/link.csv")" -gt 100 ] && break
  sleep 0.1
done
[ "$(wc -l < "$WORK/out/link.csv")" -gt 100 ] || fail "the swarm did not start"
before=$(($(wc -l < "$WORK/out/timeseries.csv") - 1))  # rows recorded before the stop: all must be kept
kill -INT $leader
t0=$(date +%s.%N)
for p in $leader $f1 $f2 $f3 $mon; do
  set +e; wait_for $p 30; rc=$?; set -e
  [ $rc -eq 130 ] || fail "process $p exited $rc, expected 130: $(tail -n 3 "$WORK"/*.log)"
done
took=$(python3 -c "import time; print(round(time.time() - $t0, 2))")
python3 -c "import sys; sys.exit(0 if $took < 1.0 else 1)" || fail "the swarm took $took s to stop"
grep -q "the leader stopped the swarm" "$WORK/a2.log" || fail "follower 2 did not hear the stop"
[ -s "$WORK/out/summary.json" ] || fail "no summary after the stop"
rows=$(($(wc -l < "$WORK/out/timeseries.csv") - 1))
[ $rows -ge $before ] && [ $rows -gt 90 ] && [ $rows -lt 3501 ] || fail "$rows rows recorded ($before before the stop)"
pass "leader stopped by SIGINT: the whole swarm stopped in $took s, $rows rows kept"
