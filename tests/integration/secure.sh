#!/usr/bin/env bash
# DDS Security end to end (docs/security.md), on the fixed-leader square (only vehicle 0 may
# publish references and commands):
#   1. skein keys makes the folder: private keys 0600, CA keys in ca-private (0700);
#   2. a secure lockstep swarm writes exactly skein sim's CSV;
#   3. a secure real-time swarm at x2 passes while two strangers act mid-flight:
#      - an outsider without credentials (skein-hostile) matches no endpoint of the swarm,
#        reads nothing, and none of its forgeries reaches a reader (the monitor and the
#        agents count no rejection and no refused command);
#      - a credentialed follower (vehicle-2's identity) is denied by access control when it
#        tries to publish a reference for follower 1, a stop, or vehicle 1's state;
#   4. with leadership free to move (controller.election), the leader's process is killed
#      mid-flight in a secure swarm: the heir's grant lets it publish references, it takes
#      the lead with term 2 and the swarm passes, with nothing rejected;
#   5. bad credentials start nothing, exit 2, and name the file and the reason: a private
#      key readable by others, a folder made for another scenario, a missing identity.
source "$(dirname "$0")/lib.sh"
s="$SRC/scenarios/secure/square_fixed_leader.yaml"
K="$WORK/keys"
"$BIN/skein" keys "$K" --scenario "$s" > "$WORK/keys.out" || fail "skein keys: $(cat "$WORK/keys.out")"
[ "$(stat -c %a "$K/vehicle-1/key.pem")" = 600 ] || fail "a private key is not 0600"
[ "$(stat -c %a "$K/ca-private")" = 700 ] || fail "ca-private is not 0700"
grep -rq "PRIVATE KEY" "$WORK/keys.out" && fail "skein keys printed a key"
pass "skein keys: $(cat "$WORK/keys.out")"

# 2. Lockstep, secure, equals skein sim.
"$BIN/skein" sim "$s" --out "$WORK/sim" -q
D=$(skein_domain 9)
"$BIN/skein" run "$s" --secure "$K" --mode lockstep --domain $D --out "$WORK/ls" -q \
  || fail "secure lockstep run exited $?: $(tail -n 3 "$WORK/ls/logs/agent-1.log")"
grep -q "DDS Security as vehicle-1" "$WORK/ls/logs/agent-1.log" || fail "agent 1 did not join with DDS Security"
cmp "$WORK/sim/timeseries.csv" "$WORK/ls/timeseries.csv" || fail "the secure lockstep CSV differs from skein sim"
pass "secure lockstep: $(($(wc -l < "$WORK/ls/timeseries.csv") - 1)) rows identical to skein sim"

# 3. Real time, secure, with an outsider and a credentialed follower acting mid-flight.
D=$(skein_domain 10)
"$BIN/skein" run "$s" --secure "$K" --mode realtime --speed 2 --domain $D --out "$WORK/rt" -q > "$WORK/rt.out" 2>&1 &
run=$!
PIDS+=($run)
for _ in $(seq 300); do [ "$( (cat "$WORK/rt/timeseries.csv" 2>/dev/null || true) | wc -l)" -gt 100 ] && break; sleep 0.1; done
"$BIN/skein-hostile" --scenario "$s" --domain $D --repeat 8 --every-ms 200 > "$WORK/outsider.json" 2> "$WORK/outsider.err" \
  || fail "the outsider failed: $(cat "$WORK/outsider.err")"
"$BIN/skein-hostile" --scenario "$s" --domain $D --repeat 8 --every-ms 200 --security "$K" --as vehicle-2 \
  > "$WORK/member.json" 2> "$WORK/member.err" || fail "the credentialed member failed: $(cat "$WORK/member.err")"
set +e
wait_for $run 120
rc=$?
set -e
[ $rc -eq 0 ] || fail "the secure swarm did not pass: exit $rc: $(cat "$WORK/rt/summary.txt" 2>/dev/null; tail -n 5 "$WORK/rt.out")"
! grep -h "rejected sample\|refused a" "$WORK/rt/logs/"*.log || fail "a forgery reached a reader"
python3 - "$WORK/outsider.json" "$WORK/member.json" "$WORK/rt/summary.json" <<'PY' || fail "security checks failed"
import json, sys
out, mem, s = (json.load(open(f)) for f in sys.argv[1:4])
m = out["matched"]
# Its own writers and readers never match each other (they ignore local samples), so every
# count here would be a process of the swarm.
assert all(v == 0 for v in m.values()), ("the outsider matched the swarm", m)
assert out["samples_read"] == 0, out
assert out["samples_sent"] > 0, out
denied = " ".join(mem["denied"])
for what in ("skein_ref_1", "write skein_mission", "write skein_state_1"):
    assert what in denied and "Not Allowed By Security" in denied, (what, mem)
assert "write skein_ref_1" not in mem["allowed"] and "write skein_mission" not in mem["allowed"], mem
assert s["link"]["refused_commands"] == 0, s["link"]
for t in s["link"]["topics"]:
    assert t["rejected"] == 0, t
    assert t["received"] > 0, t
assert s["pass"] and s["metrics"]["min_separation_m"] >= 1.0, s["metrics"]
print(f"ok: outsider matched {sum(m.values())} endpoints and read {out['samples_read']} samples of "
      f"{out['samples_sent']} sent; the member was denied: {len(mem['denied'])} entities; "
      f"swarm rejected 0, min separation {s['metrics']['min_separation_m']:.3f} m")
PY

# 4. A secure handover: the heir publishes references under its own grant.
L="$SRC/scenarios/faults/leader_lost.yaml"
"$BIN/skein" keys "$WORK/keys-lost" --scenario "$L" > /dev/null
set +e
"$BIN/skein" run "$L" --secure "$WORK/keys-lost" --mode realtime --speed 8 --domain $D --out "$WORK/lost" -q
rc=$?
set -e
[ $rc -eq 0 ] || fail "secure leader loss: exit $rc: $(cat "$WORK/lost/summary.txt" 2>/dev/null)"
grep -q "took the lead with term 2" "$WORK/lost/logs/agent-1.log" || fail "secure leader loss: agent 1 did not take the lead"
python3 - "$WORK/lost/summary.json" <<'PY' || fail "secure leader loss: checks failed"
import json, sys
s = json.load(open(sys.argv[1]))
change = [f for f in s["faults"] if f["kind"] == "leader_change"]
assert len(change) == 1 and change[0]["to"] == 1 and change[0]["term"] == 2, s["faults"]
assert all(t["rejected"] == 0 for t in s["link"]["topics"]), s["link"]["topics"]
print(f"ok: secure handover to vehicle 1 (term 2) in {change[0]['handover_s']:.2f} s; "
      f"min separation {s['metrics']['min_separation_m']:.2f} m, nothing rejected")
PY

# 5. Bad credentials: nothing starts, exit 2, the file and the reason named.
bad() {  # bad NAME EXPECTED-TEXT COMMAND...
  local name=$1 want=$2
  shift 2
  set +e
  "$@" > "$WORK/$name.out" 2>&1
  local rc=$?
  set -e
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2: $(cat "$WORK/$name.out")"
  grep -q -- "$want" "$WORK/$name.out" || fail "$name: expected '$want' in: $(cat "$WORK/$name.out")"
  pass "$name: $(grep -- "$want" "$WORK/$name.out" | head -1 | sed 's/^[0-9:.]* //')"
}
cp -r "$K" "$WORK/loose"
chmod 644 "$WORK/loose/vehicle-1/key.pem"
bad loose_key "vehicle-1/key.pem: a private key readable by others" \
  "$BIN/skein-agent" --scenario "$s" --id 1 --domain $D --security "$WORK/loose"
"$BIN/skein" keys "$WORK/other" --scenario "$SRC/scenarios/square_straight.yaml" > /dev/null
bad other_scenario 'made for scenario "square_straight", not "square_fixed_leader"' \
  "$BIN/skein" run "$s" --secure "$WORK/other" --domain $D --out "$WORK/none" -q
[ ! -e "$WORK/none" ] || fail "a refused secure run wrote outputs"
rm -r "$WORK/loose/monitor"
bad no_monitor_identity "monitor/cert.pem: missing" "$BIN/skein-monitor" --scenario "$s" --domain $D --security "$WORK/loose"
[ -z "$(survivors $D)" ] || fail "processes left behind"
pass "secure swarm: outsiders hear nothing, members are held to their permissions, bad credentials start nothing"
