#!/usr/bin/env bash
# skein sweep on a bounded, seeded grid (2 delays x 2 bursty loss rates x 2 seeds x
# compensation on/off = 16 flights of the four-way swap): one CSV row per run with every
# column, the degradation curves drawn, the same grid twice gives the same CSV, the 0 ms /
# 0 % runs equal `skein sim` of the scenario, a bad grid runs nothing (exit 2), and a used
# folder is refused (exit 2, the old sweep untouched) unless --force, which clears it, and
# an interrupted sweep (SIGINT, exit 130) writes the rows it finished; seeds draw the weather
# and the sensors too, seed 1 the scenario's own.
set -euo pipefail
BIN=${1:?usage: sweep_smoke.sh BUILD_BIN_DIR}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
s="$SRC/scenarios/avoidance/four_swap.yaml"
args=(--delay-ms 0,200 --loss 0,0.3 --burst 5 --seeds 2 --compensation on,off --jobs 2 -q)
set +e
"$BIN/skein" sweep "$s" "${args[@]}" --out "$WORK/a"; rc=$?
"$BIN/skein" sweep "$s" "${args[@]}" --out "$WORK/b"
set -e
[ $rc -le 1 ] || { echo "FAIL: exit $rc"; exit 1; }
rows=$(($(wc -l < "$WORK/a/sweep.csv") - 1))
[ "$rows" -eq 16 ] || { echo "FAIL: $rows rows, expected 16"; exit 1; }
cmp "$WORK/a/sweep.csv" "$WORK/b/sweep.csv" || { echo "FAIL: the same grid gave another CSV"; exit 1; }
for f in index.html min_separation_m_by_delay.png min_separation_m_by_loss.png hover_s_by_delay.png; do
  [ -s "$WORK/a/$f" ] || { echo "FAIL: no $f"; exit 1; }
done
# A log axis labelled at 1, 2 and 5 of each decade; the dashed worst lines have an entry.
grep -q "set ytics (1e-6, 2e-6, 5e-6, 1e-5" "$WORK/a/sweep.gp" || { echo "FAIL: a log axis without 1-2-5 labels"; exit 1; }
grep -q "title 'dashed: worst over seeds'" "$WORK/a/sweep.gp" || { echo "FAIL: the dashed worst lines have no entry"; exit 1; }
"$BIN/skein" sim "$s" --out "$WORK/sim" -q
python3 - "$WORK/a/sweep.csv" "$WORK/sim/summary.json" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows[0]) == 24, rows[0].keys()
assert {r["source"] for r in rows} == {"model"}, "no wire runs without --wire"
assert all(r["states_lost"] == "" and r["line_loss"] == "" and r["sent_kB_per_vehicle_s"] == "" for r in rows), \
    "the model measures no wire loss nor the writers' bytes"
base = [r for r in rows if r["delay_ms"] == "0" and r["loss"] == "0" and r["compensation"] == "on"]
m = json.load(open(sys.argv[2]))["metrics"]
for r in base:
    assert abs(float(r["min_separation_m"]) - m["min_separation_m"]) < 1e-5 * m["min_separation_m"], (r, m["min_separation_m"])
print("ok:", len(rows), "rows; the unimpaired runs equal skein sim")
PY
set +e
"$BIN/skein" sweep "$s" --delay-ms 20000 --out "$WORK/bad" -q 2>/dev/null; rc=$?
set -e
[ $rc -eq 2 ] || { echo "FAIL: a delay of 20 s: exit $rc, expected 2"; exit 1; }
[ ! -e "$WORK/bad/sweep.csv" ] || { echo "FAIL: a bad grid wrote a CSV"; exit 1; }
cp "$WORK/a/sweep.csv" "$WORK/a.csv"
set +e
"$BIN/skein" sweep "$s" --seeds 1 --out "$WORK/a" -q 2> "$WORK/used.err"; rc=$?
set -e
[ $rc -eq 2 ] || { echo "FAIL: a sweep into a used folder: exit $rc, expected 2"; exit 1; }
grep -q "is not empty (a previous run or sweep?): pass --force" "$WORK/used.err" || { echo "FAIL: $(cat "$WORK/used.err")"; exit 1; }
cmp "$WORK/a/sweep.csv" "$WORK/a.csv" || { echo "FAIL: the refused sweep changed the old one"; exit 1; }
"$BIN/skein" sweep "$s" --seeds 1 --out "$WORK/a" --force -q || true
[ "$(($(wc -l < "$WORK/a/sweep.csv") - 1))" -eq 1 ] || { echo "FAIL: --force: not one row"; exit 1; }
grep -q "No figures: no axis of this grid has two points" "$WORK/a/index.html" || { echo "FAIL: a 1-point sweep's page says nothing"; exit 1; }
[ ! -e "$WORK/a/hover_s_by_delay.png" ] || { echo "FAIL: --force left the old sweep's files: $(ls "$WORK/a")"; exit 1; }
echo "ok: a used folder refused, the old sweep untouched; --force cleared it"
# Interrupted (SIGINT), a sweep writes the rows it finished, the same count on the page.
"$BIN/skein" sweep "$s" --delay-ms 0,200,500 --loss 0,0.3 --seeds 50 --jobs 2 --out "$WORK/int" > "$WORK/int.out" 2>&1 &
pid=$!
sleep 2
kill -INT "$pid"
rc=0; wait "$pid" || rc=$?
[ "$rc" = 130 ] || { echo "FAIL: an interrupted sweep exited $rc, expected 130: $(tail -3 "$WORK/int.out")"; exit 1; }
rows=$(($(wc -l < "$WORK/int/sweep.csv") - 1))
[ "$rows" -gt 0 ] && [ "$rows" -lt 300 ] || { echo "FAIL: an interrupted sweep wrote $rows rows"; exit 1; }
grep -q "<p>$rows of 300 runs (the sweep was interrupted)" "$WORK/int/index.html" || { echo "FAIL: the page does not say $rows of 300"; exit 1; }
grep -q "interrupted after" "$WORK/int.out" || { echo "FAIL: no word of the interruption"; exit 1; }
echo "ok: interrupted after $rows of 300 runs: sweep.csv and the page hold them"
# A scenario with its own network: the grid replaces it, and the sweep says so (it said
# nothing: a scenario's 20 ms jitter silently became the grid's 0).
"$BIN/skein" sweep "$SRC/scenarios/network/square_turns_delay200.yaml" --delay-ms 0 --seeds 1 --jobs 1 \
  --out "$WORK/net" > /dev/null 2> "$WORK/net.err"
grep -q "its network: section (delay 200 ms, jitter 20 ms, loss 0, rate 0 kbit/s) is replaced at every grid point" \
  "$WORK/net.err" || { echo "FAIL: no word of the replaced network: $(cat "$WORK/net.err")"; exit 1; }
"$BIN/skein" sweep "$s" --delay-ms 0 --seeds 1 --jobs 1 --out "$WORK/plain" > /dev/null 2> "$WORK/plain.err"
! grep -q "network: section" "$WORK/plain.err" || { echo "FAIL: a scenario without a network warned"; exit 1; }
echo "ok: a scenario's own network, replaced by the grid, is named"
# Seeds draw the weather and the sensors too: on an exact network, two seeds of a turbulent
# flight differ, and seed 1 is the scenario as written. A flight that draws nothing says its
# seeds repeat.
w="$SRC/scenarios/weather/wind_000_light.yaml"
"$BIN/skein" sweep "$w" --delay-ms 0 --seeds 2 --jobs 2 --out "$WORK/wx" > /dev/null 2> "$WORK/wx.err" || true
! grep -q "draws nothing at random" "$WORK/wx.err" || { echo "FAIL: a turbulent flight said it draws nothing"; exit 1; }
"$BIN/skein" sim "$w" --out "$WORK/wxsim" -q --no-mcap || true
python3 - "$WORK/wx/sweep.csv" "$WORK/wxsim/summary.json" <<'PY'
import csv, json, sys
rows = {r["seed"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert sorted(rows) == ["1", "2"], rows.keys()
col = "steady_rms_formation_error_m"
assert rows["1"][col] != rows["2"][col], ("two seeds of a turbulent flight flew alike", rows["1"][col])
own = json.load(open(sys.argv[2]))["metrics"][col]
assert abs(float(rows["1"][col]) - own) <= 1e-5 * own, ("seed 1 is not the scenario as written", rows["1"][col], own)
print("ok: seeds vary the weather:", rows["1"][col], rows["2"][col], "m; seed 1 is the scenario's own")
PY
"$BIN/skein" sweep "$s" --delay-ms 0 --seeds 2 --jobs 2 --out "$WORK/same" > /dev/null 2> "$WORK/same.err" || true
grep -q "draws nothing at random without jitter or loss" "$WORK/same.err" \
  || { echo "FAIL: identical seeds flown without a word: $(cat "$WORK/same.err")"; exit 1; }
echo "ok: seeds that cannot differ are named"
echo "PASS"
