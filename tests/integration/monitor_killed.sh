#!/usr/bin/env bash
# The monitor killed (SIGKILL, skein run --kill monitor@T) mid-flight in real time: the
# swarm flies on, skein run reports it and starts a new monitor, which records from where
# the flight is; at the end the first monitor's rows fill the gap. Asserts: exit 0 (the
# criteria met), the restart in summary.json, every row present and whole, the gap under a
# second of flight, the first monitor's part kept beside.
source "$(dirname "$0")/lib.sh"
s=square_straight
set +e
"$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode realtime --speed 4 --domain "$(skein_domain 4)" \
  --kill monitor@20 --out "$WORK/m" -q
rc=$?
set -e
[ $rc -eq 0 ] || fail "exit $rc: $(cat "$WORK/m/summary.txt" 2>/dev/null)"
[ -s "$WORK/m/monitor-1/timeseries.csv" ] || fail "the first monitor's rows were not kept"
python3 - "$WORK/m" <<'PY' || fail "output checks failed"
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
restart = [f for f in s["faults"] if f["kind"] == "monitor_restart"]
assert len(restart) == 1 and 19 <= restart[0]["lost_t_s"] <= 22, s["faults"]
header, *rows = list(csv.reader(open(d + "/timeseries.csv")))
assert len(rows) == s["steps"], (len(rows), s["steps"])
assert all(len(r) == len(header) for r in rows), "a row is not whole"
gap = [r for r in rows if r[header.index("v0_x_m")] == ""]
assert len(gap) <= 50, len(gap)   # under 1 s of flight at 50 Hz
print(f"ok: monitor lost at t = {restart[0]['lost_t_s']:.2f} s; {restart[0]['rows_merged']} rows merged; "
      f"gap {len(gap)} rows")
PY
pass "the swarm outlived its monitor"
