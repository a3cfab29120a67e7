#!/usr/bin/env bash
# A swarm on a shared radio channel, on real packets: each cell flies a scenario in real
# time (x1) with `skein run` inside a network namespace of its own, every packet of which
# crosses one skein-netem channel (--rate-kbps R, a 64 kB tail-drop queue, 20 ms +- 5 ms,
# on the way in), with one-to-many delivery (--multicast) or unicast. Writes one row per
# cell to OUT/radio.csv: the verdict, when the flight started, what crossed the line
# (kbit/s over the run and in its median second, datagrams/s, tail drops, the channel's
# utilisation) and per vehicle-second, and what the vehicles' writers counted they sent
# (summary.json traffic); a cell whose median second offered more than the
# channel carries is named as one the channel cannot carry. Beside each wire cell, its twin
# in the network model (skein sim with network: the same rate, queue, delivery, delay and
# jitter): the model's verdict, what it offered the channel, how busy and what it dropped.
# Needs root. docs/network.md, "A channel of finite capacity", has the figures.
#
#   scripts/radio_channel.sh [--bin DIR] [--scenario FILE] [--rates 500,1000,2000]
#                            [--cast multicast,unicast] [--duration S] [--out DIR]
#
# The machine's share (DDS domain, namespace, netfilter queue) comes from SKEIN_SLOT
# (scripts/slot.sh); only the processes this script starts are stopped.
set -euo pipefail
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BIN=$SRC/build/bin scenario=$SRC/scenarios/network/square_turns_radio.yaml
rates=500,1000,2000 casts=multicast,unicast duration=60 out=runs/radio
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) BIN=$2; shift 2 ;;
    --scenario) scenario=$2; shift 2 ;;
    --rates) rates=$2; shift 2 ;;
    --cast) casts=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "radio_channel.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" = 0 ] || { echo "radio_channel.sh: needs root (network namespaces, netfilter queues)" >&2; exit 2; }
[[ "$duration" =~ ^[0-9]+$ ]] && [ "$duration" -ge 10 ] && [ "$duration" -le 600 ] \
  || { echo "radio_channel.sh: --duration must be 10..600 s, got '$duration'" >&2; exit 2; }
source "$SRC/scripts/slot.sh"
NS=skn$SKEIN_SLOT-rd Q=$((140 + SKEIN_SLOT)) DOMAIN=$(skein_domain 17)
mkdir -p "$out"
netem_pid=""
cleanup() {
  [ -z "$netem_pid" ] || kill -TERM "$netem_pid" 2>/dev/null || true
  ip netns del "$NS" 2>/dev/null || true
}
trap cleanup EXIT
cut=$out/scenario.yaml
# A flight cut short cannot pass through every waypoint: that criterion is left out.
sed -e "s/^duration_s: .*/duration_s: $duration/" -e '/max_waypoint_miss_m/d' "$scenario" > "$cut"
grep -q "^network:" "$cut" && { echo "radio_channel.sh: $scenario models a network of its own; fly one without network:" >&2; exit 2; }
echo "rate_kbps,cast,exit,verdict,start_s,offered_kbit_per_s,median_second_kbit_per_s,datagrams_per_s,tail_dropped,utilisation,offered_bytes_per_vehicle_s,carried_bytes_per_vehicle_s,sent_bytes_per_vehicle_s,closest_m,turn_error_m,model_verdict,model_offered_kbit_per_s,model_utilisation,model_tail_dropped,model_closest_m,model_turn_error_m" > "$out/radio.csv"
for rate in ${rates//,/ }; do
  for cast in ${casts//,/ }; do
    cell=$out/$rate-$cast
    rm -rf "$cell" "$out/model-$rate-$cast"
    { cat "$cut"; printf 'network:\n  delay_ms: 20\n  jitter_ms: 5\n  rate_kbps: %s\n  queue_kb: 64\n  delivery: %s\n' "$rate" "$cast"; } \
      > "$out/model-$rate-$cast.yaml"
    "$BIN/skein" sim "$out/model-$rate-$cast.yaml" --out "$out/model-$rate-$cast" -q || true
    ip netns del "$NS" 2>/dev/null || true
    ip netns add "$NS"
    ip -n "$NS" link set lo up
    [ "$cast" = multicast ] && ip -n "$NS" link set lo multicast on
    flag=""; [ "$cast" = multicast ] && flag=--multicast
    "$BIN/skein-netem" --netns "$NS" --queue "$Q" --rate-kbps "$rate" --queue-kb 64 --delay-ms 20 --jitter-ms 5 \
      --stats "$out/line-$rate-$cast.json" --duration $((duration + 150)) -q &
    netem_pid=$!
    sleep 1
    t0=$(date +%s.%N)
    rc=0
    ip netns exec "$NS" "$BIN/skein" run "$cut" --mode realtime --speed 1 --domain "$DOMAIN" --out "$cell" \
      --presence-timeout 60 -q $flag > "$out/run-$rate-$cast.log" 2>&1 || rc=$?
    kill -TERM "$netem_pid" 2>/dev/null || true
    wait "$netem_pid" 2>/dev/null || true
    netem_pid=""
    ip netns del "$NS" 2>/dev/null || true
    python3 - "$cell" "$out/line-$rate-$cast.json" "$rate" "$cast" "$rc" "$t0" "$out/radio.csv" "$out/model-$rate-$cast" <<'PY'
import datetime, glob, json, os, sys
cell, line, rate, cast, rc, t0, csv, model = sys.argv[1:]
l = json.load(open(line))
s = json.load(open(os.path.join(cell, "summary.json"))) if os.path.exists(os.path.join(cell, "summary.json")) else {}
m = s.get("metrics", {})
n = max(1, len(glob.glob(os.path.join(cell, "logs", "agent-*.log"))))  # one log per vehicle
# Steady flight: the line's seconds after the first quarter of them, the start-up left out.
secs = [x for x in l["seconds"] if x["bytes"] > 0]
steady = secs[len(secs) // 4: max(len(secs) // 4 + 1, len(secs) - 5)]
per_vs = sum(x["bytes"] for x in steady) / max(1, len(steady)) / n
carried_vs = sum(x.get("carried_bytes", x["bytes"]) for x in steady) / max(1, len(steady)) / n
def num(key, fmt):
    v = m.get(key)
    return format(v, fmt) if isinstance(v, (int, float)) else ""
start = ""
log = os.path.join(cell, "logs", "agent-0.log")
if os.path.exists(log):
    for ln in open(log):
        if "step 0 of" in ln:
            hh, mm, ss = ln.split()[0].split(":")
            day = datetime.datetime.fromtimestamp(float(t0))
            t = day.replace(hour=int(hh), minute=int(mm), second=0, microsecond=0).timestamp() + float(ss)
            start = f"{t - float(t0):.1f}"
            break
verdict = "PASS" if rc == "0" else ("FAIL" if rc == "1" else "ERROR")
median = l.get("offered_kbit_per_s_median_second", 0.0)
if median > float(rate):
    print(f"radio: {rate} kbit/s, {cast}: the channel cannot carry this swarm: its median second offered "
          f"{median:.0f} kbit/s")
row = [rate, cast, rc, verdict, start, f"{l['kbit_per_s']:.0f}", f"{median:.0f}", f"{l['datagrams_per_s']:.0f}",
       l["tail_dropped"],
       f"{l['utilisation']:.3f}", f"{per_vs:.0f}", f"{carried_vs:.0f}",
       f"{s['traffic']['bytes_per_vehicle_second']:.0f}" if s.get("traffic") else "", num("min_separation_m", ".3f"),
       num("max_turn_formation_error_m", ".4f")]
ms = json.load(open(os.path.join(model, "summary.json"))) if os.path.exists(os.path.join(model, "summary.json")) else {}
mc, mm = ms.get("channel", {}), ms.get("metrics", {})
row += ["PASS" if ms.get("pass") else ("FAIL" if ms else "ERROR"), f"{mc.get('offered_kbit_per_s', 0):.0f}",
        f"{mc.get('utilisation', 0):.3f}", mc.get("tail_dropped", ""),
        format(mm["min_separation_m"], ".3f") if isinstance(mm.get("min_separation_m"), (int, float)) else "",
        format(mm["max_turn_formation_error_m"], ".4f") if isinstance(mm.get("max_turn_formation_error_m"), (int, float)) else ""]
open(csv, "a").write(",".join(map(str, row)) + "\n")
print("radio:", ",".join(map(str, row)))
PY
  done
done
column -s, -t < "$out/radio.csv"
