#!/usr/bin/env bash
# bench/compare.sh on one cheap benchmark, a binary against itself: it must alternate the
# two, print one row per benchmark with both medians and their ratio, and refuse a call
# without two binaries (exit 2). Bounded: 2 rounds of about a second.
set -euo pipefail
BIN=${1:?usage: compare_smoke.sh BUILD_BIN_DIR}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
out=$("$SRC/bench/compare.sh" "$BIN/bench_core" "$BIN/bench_core" 2 PlantRk4Step 2>/dev/null)
echo "$out"
grep -Eq '^PlantRk4Step +[0-9]+ \([0-9]+-[0-9]+\) +[0-9]+ \([0-9]+-[0-9]+\) +[0-9.]+$' <<<"$out" \
  || { echo "FAIL: no PlantRk4Step row with two medians and a ratio"; exit 1; }
grep -q 'over 2 processes each' <<<"$out" || { echo "FAIL: not 2 processes per binary"; exit 1; }
set +e
"$SRC/bench/compare.sh" "$BIN/bench_core" >/dev/null 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || { echo "FAIL: one binary: exit $rc, expected 2"; exit 1; }
echo "PASS"
