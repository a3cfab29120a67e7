#!/usr/bin/env bash
# A swarm over three "hosts" on one machine, judged: network namespaces A, B and C, each
# with one interface on a bridge (namespace S, the switch), its own Cyclone configuration
# from scripts/dds-config.sh (bound to that interface, unicast discovery to the three
# addresses) and its own processes:
#   A  10.79.<slot>.1   the leader (vehicle 0) and the monitor
#   B  10.79.<slot>.2   vehicles 1 and 2
#   C  10.79.<slot>.3   vehicle 3, its wall clock 20 ms ahead (faketime) as across hosts
# and a different impairment on each link, applied on real packets by skein-netem at the
# receiving host (its INPUT, matched on the sender's address):
#   A -> B  50 ms        A -> C  300 ms        B -> C  20 % bursty loss (mean burst 5)
# Nothing leaves the namespaces: the addresses are on the bridge only.
#
# usage: scripts/three_hosts.sh [--bin DIR] [--scenario FILE] [--out DIR] [--keep]
#   --bin       skein's programs (default build/bin)
#   --scenario  a scenario of four vehicles 0..3 (default: scenarios/square_turns.yaml cut
#               to 30 s, its waypoints beyond 30 s not judged)
#   --out       where the monitor's record and every log go (default runs/three_hosts)
# Names come from SKEIN_SLOT (scripts/slot.sh): namespaces skn<slot>-h{a,b,c,s}, netfilter
# queues 130 + 3 slot .. +2, DDS domain 10 + 20 slot + 16. Needs root, ip netns, bridges and
# netfilter queues. Exit status: the monitor's (0 pass, 1 a criterion failed), 2 bad usage,
# 3 the testbed could not be built or a process failed, 77 when this machine cannot host it.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=$ROOT/build/bin SCENARIO="" OUT=runs/three_hosts KEEP=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) BIN=$2; shift 2 ;;
    --scenario) SCENARIO=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    -h|--help) sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "three_hosts.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" = 0 ] || { echo "three_hosts.sh: needs root (network namespaces, netfilter queues)" >&2; exit 77; }
source "$ROOT/scripts/slot.sh"
S=$SKEIN_SLOT
NET=10.79.$S
NS_A=skn$S-ha NS_B=skn$S-hb NS_C=skn$S-hc NS_S=skn$S-hs
DOMAIN=$(skein_domain 16)
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
rm -rf "$OUT"/{logs,monitor} && mkdir -p "$OUT/logs" "$OUT/monitor"
PIDS=()
cleanup() {
  local p ns
  for p in "${PIDS[@]:-}"; do [ -n "$p" ] && kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.3
  for ns in $NS_A $NS_B $NS_C $NS_S; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
}
trap cleanup EXIT
if [ -z "$SCENARIO" ]; then
  SCENARIO=$OUT/scenario.yaml
  sed -e 's/^duration_s: .*/duration_s: 30/' -e '/max_waypoint_miss_m/d' "$ROOT/scenarios/square_turns.yaml" > "$SCENARIO"
fi

# The hosts and the switch.
for ns in $NS_A $NS_B $NS_C $NS_S; do
  ip netns del "$ns" 2>/dev/null || true
  ip netns add "$ns" || { echo "three_hosts.sh: cannot create network namespaces" >&2; exit 77; }
  ip -n "$ns" link set lo up
done
ip -n $NS_S link add br0 type bridge || { echo "three_hosts.sh: no bridges here" >&2; exit 77; }
ip -n $NS_S link set br0 up
n=1
for ns in $NS_A $NS_B $NS_C; do
  ip link add sk${S}h$n type veth peer name sk${S}p$n
  ip link set sk${S}h$n netns "$ns"
  ip link set sk${S}p$n netns $NS_S
  ip -n "$ns" link set sk${S}h$n name eth0
  ip -n "$ns" addr add $NET.$n/24 dev eth0
  ip -n "$ns" link set eth0 up
  ip -n $NS_S link set sk${S}p$n master br0
  ip -n $NS_S link set sk${S}p$n up
  bash "$ROOT/scripts/dds-config.sh" --interface eth0 --peer $NET.1 --peer $NET.2 --peer $NET.3 > "$OUT/host$n.xml"
  n=$((n + 1))
done

# The links' impairments, at the receiving host.
Q=$((130 + 3 * S))
line() {  # line NS QUEUE FROM ARGS...
  local ns=$1 q=$2 from=$3; shift 3
  "$BIN/skein-netem" --netns "$ns" --interface eth0 --from "$from" --queue "$q" --duration 300 "$@" \
    > "$OUT/logs/netem-$q.log" 2>&1 &
  PIDS+=($!)
}
line $NS_B $Q $NET.1 --delay-ms 50
line $NS_C $((Q + 1)) $NET.1 --delay-ms 300
line $NS_C $((Q + 2)) $NET.2 --loss 0.2 --burst 5
for q in $Q $((Q + 1)) $((Q + 2)); do
  for _ in $(seq 200); do grep -q " on eth0" "$OUT/logs/netem-$q.log" 2>/dev/null && break; sleep 0.05; done
  if ! grep -q " on eth0" "$OUT/logs/netem-$q.log"; then
    grep -q "netfilter queue\|NFQUEUE" "$OUT/logs/netem-$q.log" && { echo "three_hosts.sh: no netfilter queues: $(cat "$OUT/logs/netem-$q.log")" >&2; exit 77; }
    echo "three_hosts.sh: skein-netem did not start: $(cat "$OUT/logs/netem-$q.log")" >&2
    exit 3
  fi
done

# The processes, each in its host with that host's configuration.
host() {  # host N NAME COMMAND...: runs COMMAND in host N, its log OUT/logs/NAME.log
  local n=$1 name=$2 ns; shift 2
  ns=$(eval echo "\$NS_$(echo ABC | cut -c$n)")
  ip netns exec "$ns" env CYCLONEDDS_URI="file://$OUT/host$n.xml" "$@" > "$OUT/logs/$name.log" 2>&1 &
  PIDS+=($!)
}
common=(--scenario "$SCENARIO" --mode realtime --domain "$DOMAIN" --presence-timeout 60)
clock=()
command -v faketime > /dev/null && clock=(faketime -f +0.02s)
host 1 monitor "$BIN/skein-monitor" "${common[@]}" --out "$OUT/monitor" -q --force
monitor=$!
host 1 agent-0 "$BIN/skein-agent" "${common[@]}" --id 0 --wait-monitors 1 --no-blackbox -q
host 2 agent-1 "$BIN/skein-agent" "${common[@]}" --id 1 --no-blackbox -q
host 2 agent-2 "$BIN/skein-agent" "${common[@]}" --id 2 --no-blackbox -q
host 3 agent-3 "${clock[@]}" "$BIN/skein-agent" "${common[@]}" --id 3 --no-blackbox -q
set +e
wait $monitor
rc=$?
set -e
failed=0
for p in "${PIDS[@]:4}"; do wait "$p" || failed=1; done  # the agents
for p in "${PIDS[@]:0:3}"; do kill -TERM "$p" 2>/dev/null; wait "$p" || true; done  # the lines report on exit
cat "$OUT/monitor/summary.txt" 2>/dev/null || tail -5 "$OUT/logs/monitor.log"
for q in $Q $((Q + 1)) $((Q + 2)); do
  echo "  line into $(sed -n 's/.*queue [0-9]* on eth0 in \(.*\)$/\1/p' "$OUT/logs/netem-$q.log");" \
       "$(sed -n 's/.*done: //p' "$OUT/logs/netem-$q.log")"
done
[ $failed = 0 ] || { echo "three_hosts.sh: an agent failed (logs in $OUT/logs)" >&2; exit 3; }
[ -n "$KEEP" ] && trap - EXIT
exit $rc
