#!/usr/bin/env bash
# The avoidance property (tests/test_avoidance_property.cpp) for a few cases of its family
# flown distributed in real time at --speed 10, one process per vehicle: a swap across the
# track (case 1), a follower through the leader's position (case 10), and four followers
# mirrored in a turn in light turbulence (case 114). Avoidance on in real time must keep at
# least the smaller of (the same flight without avoidance in skein sim, the safe radius),
# less 2 cm; these cases keep the safe radius in skein sim, so here too.
source "$(dirname "$0")/lib.sh"
domain=$(skein_domain 14)  # 14-16
mkdir -p "$WORK/cases"
SKEIN_PROPERTY_DUMP="$WORK/cases" "$BIN/test_avoidance_property" --gtest_filter='*/1:*/10:*/114' >/dev/null ||
  fail "the property binary failed for the chosen cases"
for c in 1 10 114; do
  "$BIN/skein" sim "$WORK/cases/${c}_off.yaml" --out "$WORK/off_$c" -q || true  # collides: exit 1 is expected
  set +e
  "$BIN/skein" run "$WORK/cases/${c}_on.yaml" --mode realtime --speed 10 --domain $domain --out "$WORK/on_$c" -q
  rc=$?
  set -e
  [ $rc -le 1 ] || fail "case $c: exit $rc"
  python3 - "$WORK/on_$c/summary.json" "$WORK/off_$c/summary.json" "$c" <<'PY' || fail "case $c: property violated"
import json, sys
on = json.load(open(sys.argv[1]))["metrics"]
off = json.load(open(sys.argv[2]))["metrics"]
R = on["avoidance"]["safe_radius_m"]
a, b = on["min_separation_m"], off["min_separation_m"]
assert a >= min(b, R) - 0.02, (a, b, R)
assert a >= R - 0.02, (a, R)
print(f"ok: case {sys.argv[3]}: real time with avoidance {a:.3f} m, sim without {b:.3f} m, R {R} m")
PY
  domain=$((domain + 1))
done
