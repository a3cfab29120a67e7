#!/usr/bin/env bash
# skein plot on shipped runs: every figure the run calls for is drawn (a PNG that is not
# empty) and only those (no pair figures for a formation that never comes within the
# caution radius, no link ages for a lockstep or sim run); one colour and dash per vehicle
# id across every figure, distinct ids distinct (read from the gnuplot script); legends are
# not gnuplot markup; index.html names every figure with an escaped alt text. --with a run
# of the same scenario is named on the page, no more; --with one of another is drawn, but
# the console warns and the page says what differs and which vehicles it leaves out; a
# delayed run draws each follower's measured link latency and every vehicle's mode; a fault
# is marked on the time axes and named in the legends, a lost vehicle's track drawn on top.
set -euo pipefail
BIN=${1:?usage: plot_figures.sh BUILD_BIN_DIR}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN/skein" sim "$SRC/scenarios/ring12_circuit.yaml" --out "$WORK/ring" -q || true
"$BIN/skein" sim "$SRC/scenarios/avoidance/headon_off.yaml" --out "$WORK/off" -q || true
"$BIN/skein" sim "$SRC/scenarios/avoidance/headon.yaml" --out "$WORK/on" -q
"$BIN/skein" plot "$WORK/ring" -q
"$BIN/skein" plot "$WORK/on" --with "$WORK/off" -q
python3 - "$WORK" <<'PY'
import json, os, re, sys
w = sys.argv[1]
base = ["topview.png", "trajectory3d.png", "altitude.png", "formation_error.png", "separation.png", "attitude.png"]
expect = {"ring": base, "on": base + ["pair.png", "angles.png", "pair_paths.png"]}
styles = {}
for run, figs in expect.items():
    d = os.path.join(w, run)
    # The filter's figure, where it changed a command (the head-on's comfort layer may leave
    # it a fraction of a second).
    safety = json.load(open(os.path.join(d, "summary.json")))["metrics"]["safety"]["vehicles"]
    if any(v["active_s"] > 0 for v in safety):
        figs = figs + ["safety.png"]
    drawn = sorted(f for f in os.listdir(d) if f.endswith(".png"))
    assert drawn == sorted(figs), (run, drawn)
    for f in figs:
        assert os.path.getsize(os.path.join(d, f)) > 5000, (run, f, "empty figure")
    gp = open(os.path.join(d, "plots.gp")).read()
    assert "noenhanced" in gp, "legends must not be gnuplot markup"
    for m in re.finditer(r"lc rgb '(#[0-9A-Fa-f]{6})' dt (\d+) title '(?:leader |follower |vehicle )?(\d+)'", gp):
        colour, dt, vid = m.group(1).upper(), m.group(2), int(m.group(3))
        styles.setdefault(vid, set()).add((colour, dt))
    html = open(os.path.join(d, "index.html")).read()
    for f in figs:
        assert f"src='{f}'" in html, (run, f, "not in index.html")
    assert "alt='Top view of every vehicle&#39;s trajectory'" in html, "alt text not escaped"
    assert "<h1>skein sim: " in html, "index.html names another program than the one that made the run"
    # The top view is no thin strip: neither axis spans less than a third of the other.
    top = gp[gp.index("set title 'Top view'"):]
    (x0, x1), (y0, y1) = [tuple(map(float, re.search(r"set %srange \[([-0-9.e+]+):([-0-9.e+]+)\]" % a, top).groups()))
                          for a in "xy"]
    assert min(x1 - x0, y1 - y0) >= max(x1 - x0, y1 - y0) / 3 - 1e-6, (run, x0, x1, y0, y1)
    assert not re.search(r"\(\d+\.\d{6} m\)", gp), "a title prints a number as %f"
assert len(styles) >= 12, sorted(styles)
for vid, s in styles.items():
    assert len(s) == 1, (vid, s, "a vehicle changes colour between figures")
pairs = [next(iter(s)) for s in styles.values()]
assert len(set(pairs)) == len(pairs), "two vehicles share a colour and dash"
print(f"ok: {len(styles)} vehicles, one style each across every figure; figures as expected")
PY
"$BIN/skein" sim "$SRC/scenarios/avoidance/headon.yaml" --out "$WORK/on2" -q
"$BIN/skein" plot "$WORK/on" --with "$WORK/on2" 2> "$WORK/same.err" > /dev/null
! grep -q "warning" "$WORK/same.err" || { echo "FAIL: --with a run of the same scenario warned: $(cat "$WORK/same.err")"; exit 1; }
grep -q "Compared with $WORK/on2 (avoid_headon, 3 vehicles), drawn dotted.</p>" "$WORK/on/index.html" \
  || { echo "FAIL: the page does not name the compared run"; exit 1; }
"$BIN/skein" plot "$WORK/on" --with "$WORK/ring" 2> "$WORK/other.err" > /dev/null
grep -q "warning: --with $WORK/ring: it flew scenario ring12_circuit" "$WORK/other.err" \
  || { echo "FAIL: no warning of another scenario: $(cat "$WORK/other.err")"; exit 1; }
grep -q "are not drawn (this run has none such)" "$WORK/other.err" || { echo "FAIL: no word of the left-out vehicles"; exit 1; }
grep -q "Compared with $WORK/ring (ring12_circuit, 12 vehicles), drawn dotted; it flew scenario ring12_circuit" "$WORK/on/index.html" \
  || { echo "FAIL: the page does not say what differs"; exit 1; }
echo "ok: --with another scenario warns, and the page names it and what differs"
# A closest pair that includes the leader (the swap through it): its encounter figures are
# drawn from the pair's own columns, and the filter's figure says what it cost each vehicle.
"$BIN/skein" sim "$SRC/scenarios/avoidance/square_swap.yaml" --out "$WORK/lead" -q
python3 -c "import json,sys; p=json.load(open(sys.argv[1]))['metrics']['min_separation_pair']; sys.exit(0 if 0 in p else 1)" \
  "$WORK/lead/summary.json" || { echo "FAIL: square_swap's closest pair no longer includes the leader: pick another run"; exit 1; }
"$BIN/skein" plot "$WORK/lead" -q || { echo "FAIL: skein plot failed on a run whose closest pair includes the leader"; exit 1; }
for f in pair.png angles.png safety.png; do
  [ "$(stat -c %s "$WORK/lead/$f" 2>/dev/null || echo 0)" -gt 5000 ] || { echo "FAIL: $f not drawn for the leader's encounter"; exit 1; }
done
grep -q "integrated over the flight: vehicle 0 " "$WORK/lead/index.html" || { echo "FAIL: the filter's cost is not on the page"; exit 1; }
echo "ok: the leader's encounter drawn, the filter's cost named"
# What the network did: under a 200 ms model, each follower's measured link latency (about
# 0.2 s, not the monitor's 0) and the modes (the followers hover until the first reference
# arrives) are drawn; a run on the ideal network has neither (checked above).
"$BIN/skein" sim "$SRC/scenarios/network/square_turns_delay200.yaml" --out "$WORK/slow" -q
"$BIN/skein" plot "$WORK/slow" -q
for f in latency.png modes.png; do
  [ "$(stat -c %s "$WORK/slow/$f" 2>/dev/null || echo 0)" -gt 5000 ] || { echo "FAIL: $f not drawn under a 200 ms link"; exit 1; }
  grep -q "src='$f'" "$WORK/slow/index.html" || { echo "FAIL: $f not on the page"; exit 1; }
done
python3 - "$WORK/slow" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/timeseries.csv")))
lat = statistics.median(float(r["v1_link_latency_s"]) for r in rows[len(rows) // 2:])
assert 0.19 < lat < 0.26, ("the latency drawn is not the link's", lat)
gp = open(sys.argv[1] + "/plots.gp").read()
assert "v1_link_latency_s" in gp and "strcol('v1_mode')" in gp, "latency.png or modes.png draws another column"
print(f"ok: the measured link latency ({lat:.3f} s) and the modes are drawn")
PY
# After a fault: a lost leader's track on top, crossed where it was last seen; a mark where
# it was lost and where the lead changed on every time axis; legends that say what became
# of each vehicle; a split (two leaders at once, a partition) shaded.
"$BIN/skein" sim "$SRC/scenarios/faults/leader_lost.yaml" --out "$WORK/lost" -q || true
sed -e 's/^duration_s: .*/duration_s: 30/' -e '/max_waypoint_miss_m/d' \
    -e 's/^criteria:/network:\n  partitions:\n    - {start_s: 10, end_s: 14, a: [0], b: [1, 2, 3]}\ncriteria:/' \
    "$SRC/scenarios/square_straight.yaml" > "$WORK/split.yaml"
"$BIN/skein" sim "$WORK/split.yaml" --out "$WORK/split" -q || true
"$BIN/skein" plot "$WORK/lost" -q
"$BIN/skein" plot "$WORK/split" -q
python3 - "$WORK/lost" "$WORK/split" <<'PY'
import json, re, sys
lost, split = sys.argv[1], sys.argv[2]
faults = json.load(open(lost + "/summary.json"))["faults"]
gone = next(f for f in faults if f["kind"] == "vehicle_lost")
lead = next(f for f in faults if f["kind"] == "leader_change")
gp = open(lost + "/plots.gp").read()
for fig in ("formation_error.png", "separation.png", "altitude.png"):
    block = gp[gp.index(fig):]
    block = block[:block.index("unset arrow")]
    assert f"set arrow from {gone['last_seen_t_s']:.4g}, graph 0" in block, (fig, "no mark where vehicle 0 was lost")
    assert f"set arrow from {lead['t_s']:.4g}, graph 0" in block and "'1 leads'" in block, (fig, "no mark where 1 took the lead")
top = gp[gp.index("topview.png"):gp.index("trajectory3d.png")]
assert f"title 'leader 0, lost at {gone['last_seen_t_s']:.4g} s'" in top, "the lost leader's legend says nothing of its loss"
assert f"title '1, leads from {lead['t_s']:.4g} s'" in top, "the heir's legend does not say it leads"
assert re.search(r"column\('v0_y_m'\)\) with lines lw 3 [^,]* notitle, '\+' using [^,]* with points pt 2", top) and \
    next(l for l in top.splitlines() if l.startswith("plot ")).endswith("title '0 last seen'"), \
    "the lost leader's track is not drawn last, crossed where last seen"
gs = open(split + "/plots.gp").read()
sep = gs[gs.index("separation.png"):]
assert "set object rect from" in sep[:sep.index("unset object")] and "'two leaders'" in sep, "the split is not shaded"
print("ok: a fault is marked on the time axes, named in the legends, the lost track on top, a split shaded")
PY
