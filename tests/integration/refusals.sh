#!/usr/bin/env bash
# A second process claiming an id already taken, and a process flying a different scenario
# file (hash), are each refused with a clear message and exit status 2; the first process
# is unaffected.
source "$(dirname "$0")/lib.sh"
s="$SRC/scenarios/square_straight.yaml"
"$BIN/skein-agent" --scenario "$s" --id 1 --domain "$(skein_domain 5)" --presence-timeout 30 > "$WORK/first.log" 2>&1 &
PIDS+=($!)
first=$!
sleep 1
set +e
"$BIN/skein-agent" --scenario "$s" --id 1 --domain "$(skein_domain 5)" --presence-timeout 20 > "$WORK/dup.log" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "duplicate id: exit $rc, expected 2 ($(cat "$WORK/dup.log"))"
grep -q "refused: vehicle id 1 is already claimed by vehicle 1 (pid $first" "$WORK/dup.log" \
  || fail "duplicate id: unclear message: $(cat "$WORK/dup.log")"
pass "duplicate id: $(grep refused "$WORK/dup.log" | sed 's/^[^ ]* //')"

sed 's/^name: .*/&  # edited copy/' "$s" > "$WORK/other.yaml"
set +e
"$BIN/skein-agent" --scenario "$WORK/other.yaml" --id 2 --domain "$(skein_domain 5)" --presence-timeout 20 > "$WORK/hash.log" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "hash mismatch: exit $rc, expected 2 ($(cat "$WORK/hash.log"))"
grep -q "refused: vehicle 1 (pid $first.*flies scenario" "$WORK/hash.log" \
  || fail "hash mismatch: unclear message: $(cat "$WORK/hash.log")"
pass "scenario mismatch: $(grep refused "$WORK/hash.log" | sed 's/^[^ ]* //')"
kill -0 "$first" || fail "the first process did not survive"
kill "$first"; wait_for "$first" 10 || true

# A second swarm on a busy domain: its monitor refuses to record the first swarm's flight,
# naming the processes it met; its agents are refused; the run says REFUSED, exit 2.
d=$(skein_domain 6)
"$BIN/skein" run "$s" --mode realtime --speed 1 --domain $d --out "$WORK/busy1" -q > "$WORK/busy1.out" 2>&1 &
PIDS+=($!)
busy=$!
# (until the first swarm flies: its monitor has recorded rows)
for _ in $(seq 300); do [ "$(wc -l < "$WORK/busy1/timeseries.csv" 2>/dev/null || echo 0)" -gt 10 ] && break; sleep 0.1; done
set +e
"$BIN/skein" run "$s" --mode realtime --speed 1 --domain $d --out "$WORK/busy2" -q --presence-timeout 10 > "$WORK/busy2.out" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "busy domain: exit $rc, expected 2 ($(cat "$WORK/busy2.out"))"
grep -q "DDS domain $d is busy: .*vehicle 0 (pid [0-9]* on " "$WORK/busy2/logs/monitor.log" \
  || fail "busy domain: the monitor did not name the other swarm: $(cat "$WORK/busy2/logs/monitor.log")"
[ ! -e "$WORK/busy2/timeseries.csv" ] || fail "busy domain: the second monitor recorded the first swarm"
pass "busy domain: $(grep -o 'DDS domain.*started' "$WORK/busy2/logs/monitor.log" | head -n 1 | cut -c1-120)..."
kill -INT "$busy"; wait_for "$busy" 20 || true
