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
