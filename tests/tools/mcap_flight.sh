#!/usr/bin/env bash
# skein sim's flight.mcap, read by independent readers and held to its timeseries.csv
# (tests/tools/mcap/flight.cjs): the default scenario, the same in the O(1) reference mode
# (trajectories instead of references), square_turns_radio (compact states, knots), and
# --no-mcap writing none.
# usage: mcap_flight.sh BUILD_BIN_DIR
set -euo pipefail
BIN=${1:?usage: $0 BUILD_BIN_DIR}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
CHECK="$SRC/tests/tools/mcap/check_flight.sh"
command -v node >/dev/null || { echo "SKIP: no node (scripts/bootstrap.sh installs nodejs)"; exit 77; }
WORK=$(mktemp -d /tmp/skein-mcap.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
s="$SRC/scenarios/square_turns.yaml"
"$BIN/skein" sim "$s" --out "$WORK/sim" -q
"$CHECK" "$WORK/sim" "$s"
{ cat "$s"; printf 'controller:\n  reference_mode: trajectory\n'; } >"$WORK/traj.yaml"
"$BIN/skein" sim "$WORK/traj.yaml" --out "$WORK/traj" -q
"$CHECK" "$WORK/traj" "$WORK/traj.yaml" | tee "$WORK/traj.log"
grep -q " 0 references or trajectories" "$WORK/traj.log" && { echo "FAIL: the trajectory mode recorded no trajectory"; exit 1; }
r="$SRC/scenarios/network/square_turns_radio.yaml"
"$BIN/skein" sim "$r" --out "$WORK/radio" -q
"$CHECK" "$WORK/radio" "$r" | tee "$WORK/radio.log"
grep -q "CompactVehicleState" "$WORK/radio.log" || { echo "FAIL: compact states were not recorded as such"; exit 1; }
"$BIN/skein" sim "$s" --out "$WORK/none" -q --no-mcap
[ ! -e "$WORK/none/flight.mcap" ] || { echo "FAIL: --no-mcap wrote flight.mcap"; exit 1; }
r16="$SRC/scenarios/network/ring16_radio.yaml"  # about 2 s of skein sim: stopped under way
"$BIN/skein" sim "$r16" --out "$WORK/stopped" -q & pid=$!
sleep 0.5
kill -INT "$pid"
rc=0; wait "$pid" || rc=$?
[ "$rc" = 130 ] || { echo "FAIL: skein sim stopped by SIGINT exited $rc, expected 130"; exit 1; }
python3 - "$WORK/stopped/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["outcome"] == "stopped" and s["pass"] is False, (s.get("outcome"), s.get("pass"))
assert 0 < s["steps"] < 11501, s["steps"]
print("ok: stopped after", s["steps"], "steps")
PY
head -1 "$WORK/stopped/summary.txt" | grep -q "STOPPED" || { echo "FAIL: summary.txt: $(head -1 "$WORK/stopped/summary.txt")"; exit 1; }
"$CHECK" "$WORK/stopped" "$r16"
echo "ok: skein sim's flight.mcap (both reference modes, compact states) decoded and equal to its CSV; --no-mcap writes none"
