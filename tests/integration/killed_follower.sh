#!/usr/bin/env bash
# A follower killed (SIGKILL) mid-flight: the monitor reports it silent within one second,
# the other vehicles keep formation and keep tracking, and the output still holds every
# row, the dead follower's up to its death.
source "$(dirname "$0")/lib.sh"
s=square_straight
"$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode realtime --speed 5 --domain "$(skein_domain 4)" --out "$WORK/k" -q \
  > "$WORK/run.out" 2>&1 &
PIDS+=($!)
run=$!
# Wait until the flight is under way (t > 20 s simulated), then kill follower 3.
for _ in $(seq 200); do
  [ -f "$WORK/k/link.csv" ] && [ "$(wc -l < "$WORK/k/link.csv")" -gt 1000 ] && break
  sleep 0.1
done
victim=$(pgrep -P "$run" -f -- "skein-agent .*--id 3 " || true)  # the launcher's child
[ -n "$victim" ] || fail "agent 3 not found"
kill -KILL "$victim"
killed_at=$(date +%s.%N)
wait_for "$run" 120 || true
grep -q "vehicle 3 silent" "$WORK/k/logs/monitor.log" || fail "monitor did not report vehicle 3 silent"
detected=$(json "$WORK/k/summary.json" '[s["detected_after_s"] for s in d["link"]["silent"] if s["id"] == 3][0]')
python3 -c "import sys; sys.exit(0 if $detected <= 1.0 else 1)" || fail "silence reported after $detected s"
python3 - "$WORK/k" <<'PY' || fail "formation or output check failed"
import csv, json, sys
d = sys.argv[1]
summary = json.load(open(d + "/summary.json"))
rows = list(csv.DictReader(open(d + "/timeseries.csv")))
steps = summary["steps"]
assert len(rows) == steps, (len(rows), steps)               # every row is there
alive3 = [r for r in rows if r["v3_x_m"] != ""]
assert 500 < len(alive3) < steps, len(alive3)               # vehicle 3 up to its death only
# Its rows end where a controller would stop using its last sample (state_timeout_s 0.5 s
# of flight), not when the monitor calls it silent (0.5 s of wall time, 2.5 s of flight at
# x5, in which dead reckoning made up a formation error the judge then blamed).
last = [x for x in summary["link"]["silent"] if x["id"] == 3][0]["last_step"]
over = float(alive3[-1]["t_s"]) - last * 0.02
assert over <= 0.5 + 1e-6, f"vehicle 3 judged {over:.2f} s past its last sample"
limit = next(c["limit"] for c in summary["criteria"] if c["name"] == "steady_rms_formation_error_m")
for f in summary["metrics"]["followers"]:
    if f["id"] in (1, 2):
        assert f["steady_rms_m"] <= limit, f                  # the others keep formation
# The others keep tracking: never a hover, and a stale reference (extrapolating) for at most
# 0.5 s of flight in all (at x5 on two cores, the dying agent's teardown can delay one).
for v in (0, 1, 2):
    modes = [r[f"v{v}_mode"] for r in rows[10:]]
    assert "hover" not in modes, (v, "hovered")
    assert modes.count("extrapolating") <= 25, (v, modes.count("extrapolating"), "rows extrapolating")
lost = [f for f in summary["faults"] if f["kind"] == "vehicle_lost"]
assert [f["id"] for f in lost] == [3], summary["faults"]          # the loss is reported
assert not summary["pass"], "a lost vehicle fails a scenario that does not expect it"
print(f"vehicle 3 flew {len(alive3)} of {steps} steps; followers 1, 2 steady rms <= {limit} m; loss reported")
PY
pass "killed follower reported silent after $detected s"
