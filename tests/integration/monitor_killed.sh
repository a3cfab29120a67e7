#!/usr/bin/env bash
# The monitor killed (SIGKILL, skein run --kill monitor@T) mid-flight in real time: the
# swarm flies on, skein run reports it and starts a new monitor, which records from where
# the flight is; at the end the record is rebuilt from the vehicles' black boxes. Asserts:
# exit 0 (the criteria met, judged on the whole flight), the restart in summary.json, every
# row present, whole and with every vehicle in it (no gap), and the oracle: wherever a
# monitor held every vehicle's own sample of a step (link.csv), its row equals the rebuilt
# row byte for byte; both monitors' parts are kept beside, with no half row; flight.mcap,
# rebuilt from the black boxes too, decodes and equals the rebuilt CSV.
source "$(dirname "$0")/lib.sh"
s=square_straight
set +e
"$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode realtime --speed 4 --domain "$(skein_domain 4)" \
  --kill monitor@20 --out "$WORK/m" -q
rc=$?
set -e
[ $rc -eq 0 ] || fail "exit $rc: $(cat "$WORK/m/summary.txt" 2>/dev/null)"
python3 - "$WORK/m" <<'PY' || fail "output checks failed"
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
restart = [f for f in s["faults"] if f["kind"] == "monitor_restart"]
assert len(restart) == 1 and 19 <= restart[0]["lost_t_s"] <= 22, s["faults"]
assert restart[0]["rebuilt_from_black_boxes"], restart
header, *rows = list(csv.reader(open(d + "/timeseries.csv")))
assert len(rows) == s["steps"], (len(rows), s["steps"])
assert all(len(r) == len(header) for r in rows), "a row is not whole"
import re
ids = [m.group(1) for h in header for m in [re.fullmatch(r"v(\d+)_x_m", h)] if m]
x = [header.index(f"v{i}_x_m") for i in ids]
assert all(all(r[c] != "" for c in x) for r in rows), "a vehicle is missing from a row"
checked = 0
for part in ("monitor-1", "monitor-2"):
    for name in ("timeseries.csv", "link.csv"):
        raw = open(f"{d}/{part}/{name}").read()
        assert raw.endswith("\n"), f"{part}/{name} ends in half a row"
    h, *mine = list(csv.reader(open(f"{d}/{part}/timeseries.csv")))
    assert h == header
    lh, *link = list(csv.reader(open(f"{d}/{part}/link.csv")))
    exact = {r[1] for r in link if all(r[lh.index(f"v{i}_step")] == r[1] for i in ids)}
    for r in mine:
        if r[1] in exact:
            assert r == rows[int(r[1])], (part, r[1])
            checked += 1
assert checked >= 0.9 * len(rows), checked
print(f"ok: monitor lost at t = {restart[0]['lost_t_s']:.2f} s; {restart[0]['black_box_records']} black-box "
      f"records; {checked} monitor rows equal the rebuilt ones")
PY
if command -v node >/dev/null; then  # flight.mcap rebuilt from the black boxes, equal to the rebuilt CSV
  "$SRC/tests/tools/mcap/check_flight.sh" "$WORK/m" "$SRC/scenarios/$s.yaml" || fail "the rebuilt flight.mcap"
fi
pass "the swarm outlived its monitor, and its record (timeseries.csv, flight.mcap) is whole"
