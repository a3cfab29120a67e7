#!/usr/bin/env bash
# The relay (skein-relay, docs/scale.md): the states of every vehicle in one batch.
#  1. Lockstep through the relay writes exactly the CSV of skein sim: the 12-vehicle swarm
#     (avoidance and the safety filter read every vehicle) and the square formation under
#     the scenario's network model (200 ms delay, 20 ms jitter), where the agents read older
#     samples than the newest batch and the gathering window closes batches.
#  2. Real time, 24 vehicles reading all-to-all through the relay, their steps spread over
#     half a period (--spread 0.5): the flight passes, the relay carries every vehicle's
#     states in batches, each agent steps at its phase; --spread in lockstep is refused.
#  3. The relay killed mid-flight (--kill relay@T): every other process flies to the end and
#     writes its logs, the monitor records every row, and the run says what was killed.
source "$(dirname "$0")/lib.sh"
for case in ring12_circuit:13 network/square_turns_delay200:14; do
  s=${case%:*}
  domain=$(skein_domain ${case#*:})
  "$BIN/skein" sim "$SRC/scenarios/$s.yaml" --out "$WORK/sim-$s" -q --no-mcap || fail "$s: skein sim failed"
  "$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode lockstep --relay --domain $domain --out "$WORK/run-$s" -q --no-mcap \
    || fail "$s: skein run --relay exited $? (logs: $WORK/run-$s/logs)"
  cmp "$WORK/sim-$s/timeseries.csv" "$WORK/run-$s/timeseries.csv" || fail "$s: the relayed CSV differs from skein sim"
  grep -q "done: [1-9][0-9]* states relayed" "$WORK/run-$s/logs/relay.log" || fail "$s: the relay relayed nothing"
  [ -z "$(survivors $domain)" ] || fail "$s: processes left behind"
  pass "$s: lockstep through the relay identical to skein sim"
done

python3 "$SRC/bench/make_swarm.py" 24 15 "$WORK/s24.yaml"
domain=$(skein_domain 15)
"$BIN/skein" run "$WORK/s24.yaml" --mode realtime --relay --spread 0.5 --domain $domain --out "$WORK/rt" -q --no-mcap \
  --presence-timeout 60 || fail "24 vehicles through the relay: skein run exited $? (logs: $WORK/rt/logs)"
python3 - "$WORK/rt" <<'PY' || fail "24 vehicles through the relay"
import glob, re, sys
d = sys.argv[1]
steps = 751
m = re.search(r"done: (\d+) states relayed in (\d+) batches", open(d + "/logs/relay.log").read())
relayed, batches = int(m.group(1)), int(m.group(2))
assert relayed >= 0.95 * 24 * steps, relayed              # nearly every state of every vehicle
assert batches <= 3 * steps, batches                      # in batches, not one by one
for f in glob.glob(d + "/logs/agent-*.log"):
    t = open(f).read()
    r = re.search(r"states received (\d+) rejected (\d+)", t)
    assert r and int(r.group(2)) == 0, f
    if "agent-0.log" not in f:                            # followers read all 23 others' states
        assert int(r.group(1)) >= 0.9 * 23 * steps, (f, r.group(1))
print(f"{relayed} states in {batches} batches")
PY
grep -q "stepping at phase 0.4792 " "$WORK/rt/logs/agent-23.log" || fail "--spread 0.5: vehicle 23 of 24 not at phase 23/48"
set +e
"$BIN/skein" run "$WORK/s24.yaml" --mode lockstep --spread 0.5 --domain $domain --out "$WORK/ls" -q 2> "$WORK/ls.err"
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "spread" "$WORK/ls.err" || fail "--spread in lockstep: exit $rc, not refused"
pass "24 vehicles all-to-all through the relay in real time: $(json "$WORK/rt/summary.json" '"PASS" if d["pass"] else "FAIL"')"
[ "$(json "$WORK/rt/summary.json" 'd["pass"]')" = True ] || fail "24 vehicles through the relay: criteria failed"

domain=$(skein_domain 16)
set +e
"$BIN/skein" run "$WORK/s24.yaml" --mode realtime --relay --kill relay@6 --domain $domain --out "$WORK/kr" -q --no-mcap \
  --presence-timeout 60 > "$WORK/kr.out" 2>&1
rc=$?
set -e
[ $rc -eq 0 ] || [ $rc -eq 1 ] || fail "relay killed: skein run exited $rc ($(tail -n 3 "$WORK/kr.out"))"
! grep -q "done: " "$WORK/kr/logs/relay.log" || fail "relay killed: the relay was not killed (it finished)"
[ "$(grep -l "done: " "$WORK"/kr/logs/agent-*.log | wc -l)" -eq 24 ] || fail "relay killed: not every agent flew to the end"
[ "$(json "$WORK/kr/summary.json" 'd["steps"]')" -eq "$(($(wc -l < "$WORK/kr/timeseries.csv") - 1))" ] \
  || fail "relay killed: the record is not whole"
grep -q "relaying 24 vehicles" "$WORK/kr/logs/relay.log" || fail "relay killed: its log is gone"
[ -z "$(survivors $domain)" ] || fail "relay killed: processes left behind"
pass "relay killed at 6 s: every agent flew on to the end, the record is whole (exit $rc)"
