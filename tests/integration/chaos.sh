#!/usr/bin/env bash
# A bounded, seeded chaos campaign (scripts/chaos.sh, 3 runs: random SIGKILLs of a
# follower, the leader or the monitor at random flight times): every run keeps the
# separation, writes complete outputs, reports its fault and leaves nothing behind.
source "$(dirname "$0")/lib.sh"
SKEIN_BIN="$BIN" bash "$SRC/scripts/chaos.sh" --runs 3 --seed 11 --out "$WORK/chaos" || fail "a chaos run did not hold"
pass "3 seeded random kills held"
