#!/usr/bin/env bash
# Clocks that differ, as across hosts: a real-time square flown by hand, one process per
# vehicle, follower 2's wall clock 50 ms ahead and follower 3's 50 ms behind (faketime).
# Each process counts its steps on its own clock, so the others' samples look 50 ms older or
# younger than they are; the links' measured margins absorb it (docs/network.md, "Clocks").
# Asserted: no leader change, nothing rejected, PASS, and the steady RMS formation error
# within 2x of the same flight in skein sim (or under 0.1 mm, where both are at the noise of
# real-time scheduling; the criterion is 10 mm).
source "$(dirname "$0")/lib.sh"
command -v faketime > /dev/null || { echo "SKIP: faketime is not installed (scripts/bootstrap.sh installs it)"; exit 77; }
sed -e 's/^duration_s: .*/duration_s: 30/' -e '/max_waypoint_miss_m/d' "$SRC/scenarios/square_straight.yaml" > "$WORK/sq.yaml"
"$BIN/skein" sim "$WORK/sq.yaml" --out "$WORK/sim" -q || fail "skein sim failed"
D=$(skein_domain 17)
mkdir -p "$WORK/rt"
"$BIN/skein-monitor" --scenario "$WORK/sq.yaml" --mode realtime --domain "$D" --out "$WORK/rt" -q > "$WORK/monitor.log" 2>&1 &
PIDS+=($!)
monitor=$!
for id in 0 1 2 3; do
  pre=()
  [ $id = 2 ] && pre=(faketime -f +0.05s)
  [ $id = 3 ] && pre=(faketime -f -0.05s)
  "${pre[@]}" "$BIN/skein-agent" --scenario "$WORK/sq.yaml" --id $id --mode realtime --domain "$D" --wait-monitors 1 \
    --no-blackbox -q > "$WORK/agent-$id.log" 2>&1 &
  PIDS+=($!)
done
set +e
wait_for $monitor 120
rc=$?
set -e
for p in "${PIDS[@]:1}"; do wait_for "$p" 30 || fail "an agent failed: $(tail -3 "$WORK"/agent-*.log)"; done
[ $rc -eq 0 ] || fail "the monitor exited $rc: $(cat "$WORK/rt/summary.txt" 2>/dev/null || tail "$WORK/monitor.log")"
! grep -h "rejected sample\|took the lead" "$WORK"/agent-*.log || fail "a sample was rejected or the leader changed"
python3 - "$WORK/rt/summary.json" "$WORK/sim/summary.json" <<'PY' || fail "the offset clocks cost formation"
import json, sys
rt, sim = (json.load(open(p)) for p in sys.argv[1:])
changes = [f for f in rt["faults"] if f["kind"] == "leader_change"]
assert not changes, changes
a, b = rt["metrics"]["steady_rms_formation_error_m"], sim["metrics"]["steady_rms_formation_error_m"]
print(f"steady RMS with clocks +-50 ms: {a:.3g} m; skein sim: {b:.3g} m")
assert a <= max(2 * b, 1e-4), (a, b)
PY
pass "+-50 ms clock offsets: no leader change, PASS"
