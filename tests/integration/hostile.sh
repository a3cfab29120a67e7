#!/usr/bin/env bash
# A stranger on the domain (tests/hostile, built against the IDL, security off) sends, mid-
# flight, ten rounds of: a stop claiming to come from the leader, a Presence claiming
# vehicle 2 with an earlier start, a state for vehicle 1 with a step 10^12 ahead, a copy of
# vehicle 1's real state 3 m off (plausible in every field), and follower 2's reference
# horizon as follower 1's. The swarm flies on: exit 0 and every criterion met; no process
# stops or refuses itself; the forgeries are counted (the monitor's refused commands, the
# states rejected as "step from the future", the copied state and reference as "forged
# writer") and the agents log the refused stop; the metrics equal a clean run's in skein
# sim to within real-time noise.
source "$(dirname "$0")/lib.sh"
s="$SRC/scenarios/square_straight.yaml"
D=$(skein_domain 13)
"$BIN/skein" sim "$s" --out "$WORK/clean" -q
"$BIN/skein" run "$s" --mode realtime --speed 2 --domain $D --out "$WORK/run" -q > "$WORK/run.out" 2>&1 &
run=$!
PIDS+=($run)
for _ in $(seq 300); do [ "$( (cat "$WORK/run/timeseries.csv" 2>/dev/null || true) | wc -l)" -gt 100 ] && break; sleep 0.1; done
"$BIN/skein-hostile" --scenario "$s" --domain $D --repeat 10 --every-ms 200 > "$WORK/hostile.out" 2>&1 \
  || fail "the hostile program failed: $(cat "$WORK/hostile.out")"
set +e
wait_for $run 120
rc=$?
set -e
[ $rc -eq 0 ] || fail "the swarm did not fly on: exit $rc: $(cat "$WORK/run/summary.txt" 2>/dev/null; tail -n 5 "$WORK/run.out")"
grep -q "refused a stop command claiming vehicle 0" "$WORK/run/logs/agent-1.log" \
  || fail "agent 1 did not log the refused stop: $(tail -n 5 "$WORK/run/logs/agent-1.log")"
! grep -q "refused: vehicle id 2" "$WORK/run/logs/agent-2.log" || fail "vehicle 2 was evicted"
python3 - "$WORK/run/summary.json" "$WORK/clean/summary.json" <<'PY' || fail "summary checks failed"
import json, sys
s, c = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert s["link"]["refused_commands"] >= 1, s["link"]
states = next(t for t in s["link"]["topics"] if t["topic"] == "skein_state_*")
future = states["rejected_by_reason"].get("step from the future", 0)
assert future >= 1, states
refs = next(t for t in s["link"]["topics"] if t["topic"] == "skein_ref_*")
forged = (states["rejected_by_reason"].get("forged writer", 0), refs["rejected_by_reason"].get("forged writer", 0))
assert min(forged) >= 1, (states, refs)
sep, sep0 = s["metrics"]["min_separation_m"], c["metrics"]["min_separation_m"]
assert abs(sep - sep0) < 0.05, (sep, sep0)
err, err0 = s["metrics"]["steady_rms_formation_error_m"], c["metrics"]["steady_rms_formation_error_m"]
assert err < 0.01 and err0 < 0.01, (err, err0)
print(f"ok: refused commands {s['link']['refused_commands']}, future states rejected {future}, "
      f"forged-writer states {forged[0]} and references {forged[1]}; "
      f"min separation {sep:.3f} m (clean {sep0:.3f}), steady RMS {err:.2e} m (clean {err0:.2e})")
PY
pass "a stranger's forged stop, eviction, far-future and copied states and copied reference changed nothing"
