#!/usr/bin/env bash
# A free-running distributed flight at 10x real time meets the scenario's pass criteria,
# no vehicle ever hovers once the first reference has arrived (followers hover at step 0 in
# every mode; a brief `extrapolating` is allowed: at x10 the 0.2 s reference timeout is
# 20 ms of wall clock, within a 2-core VM's scheduling hiccups), and the link statistics
# are in the summary.
source "$(dirname "$0")/lib.sh"
s=square_straight
"$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode realtime --speed 10 --domain "$(skein_domain 3)" --out "$WORK/rt" -q \
  || { cat "$WORK/rt/summary.txt" 2>/dev/null; fail "realtime run exited $?"; }
[ "$(json "$WORK/rt/summary.json" 'd["pass"]')" = True ] || fail "criteria failed"
[ "$(json "$WORK/rt/summary.json" 'd["link"]["mode"]')" = realtime ] || fail "no link statistics"
rx=$(json "$WORK/rt/summary.json" 'd["link"]["topics"][0]["received"]')
[ "$rx" -gt 10000 ] || fail "monitor received only $rx states"
# Every process's control timing is in the summary (the overload report).
json "$WORK/rt/summary.json" 'len(d["metrics"]["overload"]) == 4 and all(o["steps"] > 1000 for o in d["metrics"]["overload"])' \
  | grep -q True || fail "no overload report for every process"
python3 - "$WORK/rt/timeseries.csv" <<'PY' || fail "a vehicle hovered"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
modes = {k: set(r[k] for r in rows[10:]) for k in rows[0] if k.endswith("_mode")}
bad = {k: m for k, m in modes.items() if "hover" in m}
sys.exit(1 if bad else 0)
PY
pass "speed 10: criteria met; $(json "$WORK/rt/summary.json" '"steady rms %.2e m, state latency p50 %.0f us p99 %.0f us" % (d["metrics"]["steady_rms_formation_error_m"], d["link"]["topics"][0]["latency_us"]["p50"], d["link"]["topics"][0]["latency_us"]["p99"])')"
