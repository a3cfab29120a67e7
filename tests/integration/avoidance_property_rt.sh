#!/usr/bin/env bash
# The separation property (tests/test_avoidance_property.cpp) for a few of its cases flown
# distributed in real time at --speed 5, one process per vehicle: two followers swapping
# across the track in a turn (case 0, the legacy family), five to a permutation of their
# slots (case 1, crossing) and three through the leader (case 3, squeeze). Protected in real time,
# each must keep at least the smaller of (the same flight unprotected in skein sim, the safe
# radius), less 2 cm; these cases keep the safe radius in skein sim, so here too.
source "$(dirname "$0")/lib.sh"
domain=$(skein_domain 14)  # 14-16
mkdir -p "$WORK/cases"
SKEIN_PROPERTY_DUMP="$WORK/cases" "$BIN/test_avoidance_property" --gtest_filter='*/0:*/1:*/3' >/dev/null ||
  fail "the property binary failed for the chosen cases"
for c in 0 1 3; do
  "$BIN/skein" sim "$WORK/cases/${c}_off.yaml" --out "$WORK/off_$c" -q || true  # unprotected it collides: exit 1 is expected
  set +e
  "$BIN/skein" run "$WORK/cases/${c}_on.yaml" --mode realtime --speed 5 --domain $domain --out "$WORK/on_$c" -q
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
