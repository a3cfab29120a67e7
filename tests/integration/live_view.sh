#!/usr/bin/env bash
# The live view in a browser: a real-time flight under `skein run --http PORT`, inside a
# network namespace this test creates with only its loopback (so neither the swarm nor the
# browser can reach anything else), loaded in headless Chromium mid-flight. Asserts: the
# page and /state are served, /state holds every vehicle, the screenshot shows every
# vehicle, each as a dot of its own palette colour (a pixel check of the PNG), the page
# starts with its strip charts' recent history, and a killed vehicle stays listed, silent.
# Needs root, `ip netns` and chromium; exits 77 (skipped) without them.
source "$(dirname "$0")/lib.sh"
command -v chromium >/dev/null || { echo "SKIP: no chromium"; exit 77; }
NS=skn$SKEIN_SLOT-web
PORT=$((18000 + SKEIN_SLOT))
new_netns $NS
in_ns() { ip netns exec $NS "$@"; }
ip netns exec $NS "$BIN/skein" run "$SRC/scenarios/square_straight.yaml" --mode realtime --speed 1 --domain "$(skein_domain 7)" \
  --out "$WORK/web" --http $PORT -q > "$WORK/run.out" 2>&1 &
run=$!
PIDS+=($run)
state() { in_ns python3 -c "import urllib.request,sys; print(urllib.request.urlopen('http://127.0.0.1:$PORT/state', timeout=2).read().decode())" 2>/dev/null; }
for _ in $(seq 150); do
  [ "$(state | python3 -c 'import json,sys; print(len(json.load(sys.stdin).get("vehicles", [])))' 2>/dev/null)" = 4 ] && break
  sleep 0.1
done
state > "$WORK/state.json"
python3 - "$WORK/state.json" <<'PY' || fail "/state does not hold every vehicle: $(head -c 300 "$WORK/state.json")"
import json, sys
s = json.load(open(sys.argv[1]))
assert sorted(v["id"] for v in s["vehicles"]) == [0, 1, 2, 3], s
assert all(v["mode"] in ("tracking", "extrapolating", "hover") for v in s["vehicles"]), s
# What each vehicle measured on its link: a follower's margin (at least one control period
# in real time), the leader's 0.
assert all(v["link_latency_s"] is not None and v["link_latency_s"] >= 0 for v in s["vehicles"]), s
assert [v["link_latency_s"] for v in s["vehicles"] if v["role"] == "leader"] == [0], s
PY
in_ns python3 -c "import urllib.request; assert b'<canvas id=\"top\"' in urllib.request.urlopen('http://127.0.0.1:$PORT/', timeout=2).read()" \
  || fail "the page is not served"
sleep 2  # a few seconds of flight: trails and strip charts have data
timeout 60 ip netns exec $NS chromium --headless=new --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync --disable-default-apps --disable-extensions \
  --no-default-browser-check --user-data-dir="$WORK/chrome" --timeout=4000 --window-size=1280,900 \
  --screenshot="$WORK/live.png" "http://127.0.0.1:$PORT/" > "$WORK/chrome.log" 2>&1 || true
[ -s "$WORK/live.png" ] || fail "no screenshot: $(tail -n 5 "$WORK/chrome.log")"
python3 - "$WORK/live.png" <<'PY' || fail "the screenshot does not show every vehicle"
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n"
pos, idat, w = 8, b"", 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
        assert depth == 8 and ctype in (2, 6), (depth, ctype)
        bpp = 3 if ctype == 2 else 4
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
raw, stride = zlib.decompress(idat), w * bpp
rows, prev = [], bytearray(stride)
for y in range(h):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b, c = prev[i], prev[i - bpp] if i >= bpp else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(bytes(line))
    prev = line
count = {}
for line in rows:
    for x in range(0, stride, bpp):
        count[line[x:x + 3]] = count.get(line[x:x + 3], 0) + 1
palette = ["4477AA", "EE6677", "228833", "CCBB44"]  # vehicles 0-3 (skein plot's palette)
seen = {c: count.get(bytes.fromhex(c), 0) for c in palette}
print("pixels of each vehicle's colour:", seen)
assert all(n >= 40 for n in seen.values()), seen
PY
# A page loaded mid-flight has its strip charts' last 60 s (not an empty chart).
in_ns python3 - $PORT <<'PY' || fail "the page holds no strip-chart history"
import json, re, sys, urllib.request
page = urllib.request.urlopen(f"http://127.0.0.1:{sys.argv[1]}/", timeout=2).read().decode()
h = json.loads(re.search(r"const history=(\[.*?\]);", page).group(1))
assert len(h) >= 20 and h[-1][0] - h[0][0] >= 2.0, h[:3]
print(f"ok: the page starts with {len(h)} strip-chart points over {h[-1][0] - h[0][0]:.1f} s")
PY
# A second monitor on the same port is refused (exit 2), and leaves no outputs behind.
set +e
in_ns "$BIN/skein-monitor" --scenario "$SRC/scenarios/square_straight.yaml" --mode realtime --domain "$(skein_domain 8)" \
  --out "$WORK/second" --http $PORT -q > "$WORK/second.log" 2>&1
rc=$?
set -e
[ $rc = 2 ] || fail "a second monitor on port $PORT exited $rc: $(tail -2 "$WORK/second.log")"
grep -q "port is in use" "$WORK/second.log" || fail "the second monitor did not say the port is in use"
[ ! -e "$WORK/second/timeseries.csv" ] || fail "the refused monitor left a timeseries.csv"
pass "a second monitor on port $PORT: refused, exit 2"
# A killed vehicle stays on the page, drawn as silent where it was last heard.
victim=$(pgrep -P "$run" -f -- "skein-agent .*--id 3 " || true)
[ -n "$victim" ] || fail "agent 3 not found"
kill -KILL "$victim"
for _ in $(seq 50); do
  state > "$WORK/state.json"
  python3 -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if [v for v in s['vehicles'] if v['id'] == 3 and v['silent']] else 1)" \
    "$WORK/state.json" 2>/dev/null && break
  sleep 0.1
done
python3 - "$WORK/state.json" <<'PY' || fail "the killed vehicle is not shown as silent: $(head -c 400 "$WORK/state.json")"
import json, sys
s = json.load(open(sys.argv[1]))
ids = sorted(v["id"] for v in s["vehicles"])
three = [v for v in s["vehicles"] if v["id"] == 3]
assert ids == [0, 1, 2, 3], ids
assert three[0]["silent"] and "x" in three[0], three
print("ok: vehicle 3, killed, is listed silent at its last position")
PY
kill -TERM $run
wait_for $run 30 || true
pass "live view: every vehicle on the page and in /state, in headless Chromium inside $NS"
