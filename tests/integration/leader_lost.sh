#!/usr/bin/env bash
# The leader's process killed (SIGKILL, from the scenario's `faults:`) mid-flight in real
# time, on a straight leg and inside a turn: follower 1 takes the lead with term 2 within
# 2 s of the leader's last sample, the others never hover, the new leader completes the
# mission (the waypoint criterion passes on its flight), no separation breach, the formation
# settles within 15 s, the summary lists the lost leader and the handover, and every row
# is in the output.
source "$(dirname "$0")/lib.sh"
domain=$(skein_domain 3)  # 3-4 (the integration tests run one at a time)
for s in leader_lost leader_lost_in_turn; do
  set +e
  "$BIN/skein" run "$SRC/scenarios/faults/$s.yaml" --mode realtime --speed 8 --domain $domain --out "$WORK/$s" -q
  rc=$?
  set -e
  [ $rc -eq 0 ] || fail "$s: exit $rc: $(cat "$WORK/$s/summary.txt" 2>/dev/null)"
  grep -q "took the lead with term 2" "$WORK/$s/logs/agent-1.log" || fail "$s: agent 1 did not log the takeover"
  python3 - "$WORK/$s" "$s" <<'PY' || fail "$s: fault checks failed"
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
faults = s["faults"]
lost = [f for f in faults if f["kind"] == "vehicle_lost"]
change = [f for f in faults if f["kind"] == "leader_change"]
assert [f["id"] for f in lost] == [0], faults
assert len(change) == 1 and change[0]["to"] == 1 and change[0]["term"] == 2, faults
assert change[0]["handover_s"] <= 2.0, change
assert s["metrics"]["min_separation_m"] >= 1.0, s["metrics"]["min_separation_m"]
rows = list(csv.DictReader(open(d + "/timeseries.csv")))
assert len(rows) == s["steps"], (len(rows), s["steps"])
t0 = change[0]["t_s"] - change[0]["handover_s"]
during = [r for r in rows if t0 <= float(r["t_s"]) <= t0 + 5]
for v in (2, 3):
    modes = {r[f"v{v}_mode"] for r in during}
    assert "hover" not in modes, (v, modes)
print(f"ok: {sys.argv[2]}: handover {change[0]['handover_s']:.2f} s, followers held, "
      f"min separation {s['metrics']['min_separation_m']:.2f} m, waypoints met")
PY
  domain=$((domain + 1))
done
