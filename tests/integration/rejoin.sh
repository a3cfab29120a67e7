#!/usr/bin/env bash
# A follower killed (SIGKILL) and started again mid-flight (skein run --kill 3@10
# --restart 3@34, real time x2: the restart comes after the dead process's DDS lease of
# 10 s wall clock). The new process reads the running mission, starts 5 m behind its slot,
# flies to it, and the run passes: nobody lost, the rejoin reported, follower 3 on its slot
# at the end, no separation breach.
source "$(dirname "$0")/lib.sh"
set +e
"$BIN/skein" run "$SRC/scenarios/square_straight.yaml" --mode realtime --speed 2 --domain "$(skein_domain 4)" \
  --kill 3@10 --restart 3@34 --out "$WORK/r" -q
rc=$?
set -e
[ $rc -eq 0 ] || fail "exit $rc: $(cat "$WORK/r/summary.txt" 2>/dev/null)"
grep -q "rejoining the flight at step" "$WORK/r/logs/agent-3.log" || fail "agent 3 did not rejoin"
python3 - "$WORK/r" <<'PY' || fail "rejoin checks failed"
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
back = [f for f in s["faults"] if f["kind"] == "vehicle_rejoined"]
assert len(back) == 1 and back[0]["id"] == 3, s["faults"]
assert not [f for f in s["faults"] if f["kind"] == "vehicle_lost"], s["faults"]
assert s["metrics"]["min_separation_m"] >= 1.0
rows = list(csv.DictReader(open(d + "/timeseries.csv")))
tail = [float(r["f3_err_m"]) for r in rows[-250:] if r["f3_err_m"]]
assert tail and max(tail) < 0.05, max(tail) if tail else None
print(f"ok: vehicle 3 back at t = {back[0]['t_s']:.2f} s, on its slot within {max(tail) * 100:.1f} cm at the end")
PY
pass "a restarted follower rejoined"
