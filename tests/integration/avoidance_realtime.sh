#!/usr/bin/env bash
# The avoidance cases flown distributed in real time (one process per vehicle), at --speed
# 10, the four-way swap (five agents and a monitor on two cores) at 5, whose 2 ms wall
# period at 10 left its steady formation error at the criterion's edge (0.0104 against
# 0.01 once on CI), and the swaps through the leader (five agents) and on a circle (seven)
# at 4: each keeps the safe radius and meets its criteria, and the monitor's summary counts
# the activations and the time spent avoiding.
source "$(dirname "$0")/lib.sh"
domain=$(skein_domain 8)  # 8-13
for c in headon crossing turn four_swap square_swap circle_swap; do
  s="$SRC/scenarios/avoidance/$c.yaml"
  set +e
  speed=10
  [ $c = four_swap ] && speed=5
  [ $c = square_swap ] || [ $c = circle_swap ] && speed=4
  "$BIN/skein" run "$s" --mode realtime --speed $speed --domain $domain --out "$WORK/$c" -q
  rc=$?
  set -e
  [ $rc -eq 0 ] || fail "$c: exit $rc: $(cat "$WORK/$c/summary.txt" 2>/dev/null)"
  python3 - "$WORK/$c/summary.json" "$c" <<'PY' || fail "$c: summary checks failed"
import json, sys
d = json.load(open(sys.argv[1]))
safe = next(c["limit"] for c in d["criteria"] if c["name"] == "min_separation_m")
sep = d["metrics"]["min_separation_m"]
assert sep >= safe, (sep, safe)
av = {a["id"]: a for a in d["metrics"]["avoidance"]["vehicles"]}
assert av[1]["activations"] >= 1 and av[2]["activations"] >= 1, av
print(f"ok: {sys.argv[2]}: min separation {sep:.2f} m >= {safe} m; follower 1 avoided "
      f"{av[1]['activations']}x for {av[1]['time_s']:.2f} s")
PY
  domain=$((domain + 1))
done
