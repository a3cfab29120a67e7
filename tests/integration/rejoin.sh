#!/usr/bin/env bash
# Vehicles killed (SIGKILL) and started again mid-flight, real time x2 (skein run --kill
# ID@10 --restart ID@34: the restart comes after the dead process's DDS lease of 10 s wall
# clock). The new process reads the running mission, starts 4 m above its slot and
# descends into it. Cases: follower 3 (it ends on its slot); the leader 0, after follower 1
# took over (it steps down and flies the origin slot the heir assigned; one leader, term
# 2, at the end). Both runs pass: nobody lost, the rejoin reported, no separation breach.
source "$(dirname "$0")/lib.sh"
for who in 3 0; do
  set +e
  "$BIN/skein" run "$SRC/scenarios/square_straight.yaml" --mode realtime --speed 2 --domain "$(skein_domain 4)" \
    --kill $who@10 --restart $who@34 --out "$WORK/r$who" -q
  rc=$?
  set -e
  [ $rc -eq 0 ] || fail "vehicle $who: exit $rc: $(cat "$WORK/r$who/summary.txt" 2>/dev/null)"
  grep -q "rejoining the flight at step" "$WORK/r$who/logs/agent-$who.log" || fail "agent $who did not rejoin"
  python3 - "$WORK/r$who" "$who" <<'PY' || fail "vehicle $who: rejoin checks failed"
import csv, json, sys
d, who = sys.argv[1], int(sys.argv[2])
s = json.load(open(d + "/summary.json"))
back = [f for f in s["faults"] if f["kind"] == "vehicle_rejoined"]
assert len(back) == 1 and back[0]["id"] == who, s["faults"]
assert not [f for f in s["faults"] if f["kind"] == "vehicle_lost"], s["faults"]
assert s["metrics"]["min_separation_m"] >= 1.0, s["metrics"]["min_separation_m"]
rows = list(csv.DictReader(open(d + "/timeseries.csv")))
last = rows[-1]
leaders = [v for v in range(4) if last[f"v{v}_role"] == "leader"]
if who == 0:
    assert leaders == [1] and last["v1_term"] == "2" and last["v0_term"] == "2", (leaders, last["v0_term"])
    err = [float(r["v0_reported_err_m"]) for r in rows[-250:] if r["v0_reported_err_m"]]
else:
    assert leaders == [0], leaders
    err = [float(r["f3_err_m"]) for r in rows[-250:] if r["f3_err_m"]]
assert err and max(err) < 0.05, max(err) if err else None
print(f"ok: vehicle {who} back at t = {back[0]['t_s']:.2f} s, on its slot within {max(err) * 100:.1f} cm at the end; "
      f"leader {leaders[0]}, min separation {s['metrics']['min_separation_m']:.2f} m")
PY
done
pass "restarted vehicles rejoined (a follower, and the old leader under its heir)"
