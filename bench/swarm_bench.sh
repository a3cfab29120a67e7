#!/usr/bin/env bash
# Distributed-swarm benchmarks on this machine (loopback, the shipped Cyclone config).
# Bounded: every run is a scenario of fixed simulated length. Writes a report to stdout.
#   1. ddsperf ping-pong round trip (Cyclone's own tool), the reference;
#   2. one-way latency of a state sample between agent processes (two followers that read
#      each other for the consensus) and to the monitor, realtime x1;
#   3. vehicle processes in real time at the default rates (50 Hz control, 1 kHz plant):
#      missed control deadlines, CPU per agent and its peak RSS, for N = 24, 48, 56, 64 on a
#      ring consensus graph with avoidance and election on (so every vehicle reads every
#      other's state: all-to-all traffic), in both reference modes at 48 to 64, and N = 64,
#      96 on a true ring (fixed leader, avoidance off: each follower reads its two
#      neighbours and its reference); all-to-all through skein-relay (--relay) at 64, 80
#      and 96; RT_SWARMS="N GRAPH,..." flies another list;
#   4. lockstep speed (simulated s per wall s) for 4 and 12 vehicles, under SCHED_BATCH
#      (what lockstep uses) and the default policy, alternately, three rounds;
#   5. DDS Security against plain DDS, side by side: the swarm of 2., flown alternately
#      plain and secure (skein keys), three times each: one-way state latency to the
#      monitor, CPU per vehicle process and its peak RSS;
#   6. against the swarm's size N = 4, 12, 50, 100, 200: single-process skein sim speed, and
#      the leader's bytes per second in both reference modes (bench_leader_bytes);
#   7. one-way latency against Cyclone's own, like with like: ddsperf ping 50Hz size 256 /
#      pong (one way = half the round trip) in its listener and its waitset mode, against
#      the state samples of 1 and of 3 skein agents at the monitor, timed on arrival (a
#      listener) and at the take (after a waitset wake-up); alternately, three rounds. With
#      BASELINE_BIN=DIR, a second build's agents fly too (before and after a change);
#   8. one state sample's hop split in parts (bench_hop, 10 s at 50 Hz, three rounds): the
#      write call, arrival in the reader (a listener in Cyclone's receive thread) and the
#      application's take after its waitset wakes; with the writer's instance held (as skein
#      writes) and unheld, alternately; and a second write right after the first;
#   9. what a lockstep step costs (make_swarm.py swarms of 4 and 12, all-to-all, trajectory
#      mode and a true ring): UDP datagrams, CPU of every process and wall time per step, in
#      a network namespace of the run's own (root only). SWARMS9 replaces the list.
#  10. scale (docs/scale.md): skein sim of make_swarm.py level flights with avoidance, the
#      safety filter and the election on, N = 10, 100, 200, 500, 1000, 2000 (SCALE_NS
#      replaces the list; 20 s simulated, SCALE_S changes it), without flight.mcap: wall
#      time, real-time factor, CPU (user + system), CPU per vehicle-step, peak RSS; at
#      SCALE_THREADS threads (default: every core), and 1000 vehicles at 1 and 2 threads.
#  11. latency while the swarm grows: the monitor's take of every state (median and p99 over
#      the flight) for swarms of 1, 16 and 64 (LAT_NS), beside a bare Cyclone hop (bench_hop:
#      the same type, 50 Hz, a writer that sleeps between samples), alternately, three rounds.
#      Beyond one vehicle a true ring (fixed leader, avoidance off): an all-to-all swarm of 64
#      is past what two cores carry (section 3), and its latency would measure the overload.
#      LAT_SPREAD=F flies the swarms with skein run --spread F (their steps' phases spread).
# usage: bench/swarm_bench.sh [BUILD_BIN_DIR] [SECTION...]   (default build/bin, all sections)
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,/^# usage/p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
SRC=$(cd "$(dirname "$0")/.." && pwd)
BIN=${1:-$SRC/build/bin}
SECTIONS=${*:2}
want() { [ -z "$SECTIONS" ] || [[ " $SECTIONS " == *" $1 "* ]]; }
export CYCLONEDDS_URI="file://$SRC/dds/cyclonedds-loopback.xml"
WORK=$(mktemp -d /tmp/skein-bench.XXXXXX)
source "$SRC/scripts/slot.sh"   # DDS domains of this run's slot: other swarms are not disturbed
pong=""
trap '[ -n "$pong" ] && kill "$pong" 2>/dev/null; rm -rf "$WORK"' EXIT
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(date -u +%F)"

if want 1; then
echo "== 1. ddsperf ping-pong (round trip, 12-byte samples, 5 s)"
ddsperf -i "$(skein_domain 0)" -D 7 pong > /dev/null 2>&1 &
pong=$!
ddsperf -i "$(skein_domain 0)" -D 5 ping 2>&1 | grep -E ' size 12 ' | tail -1 | sed 's/^.*size/  size/'
kill "$pong" 2>/dev/null || true; wait "$pong" 2>/dev/null || true; pong=""
fi

if want 2; then
echo "== 2. one way to the monitor (it takes on arrival), and the followers' age at use (they take once a step); leader + 2 followers, realtime x1, 20 s"
python3 "$SRC/bench/make_swarm.py" 3 20 "$WORK/s3.yaml"
"$BIN/skein" run "$WORK/s3.yaml" --mode realtime --speed 1 --domain "$(skein_domain 1)" --out "$WORK/s3" -q
grep -h "age at use" "$WORK/s3/logs/agent-1.log" "$WORK/s3/logs/agent-2.log" | sed 's/^.*skein-agent/  follower/'
json "$WORK/s3/summary.json" '"  monitor, states: %d samples, p50 %.0f us, p90 %.0f us, p99 %.0f us, max %.0f us" % tuple([d["link"]["topics"][0]["received"]] + [d["link"]["topics"][0]["latency_us"][k] for k in ("p50", "p90", "p99", "max")])'
fi

if want 3; then
echo "== 3. vehicle processes in real time (20 s simulated at x1; deadline = next control step)"
# RT_SWARMS="N GRAPH,..." replaces the list; a GRAPH ending in -traj flies the trajectory
# reference mode, one ending in -relay carries the states through skein-relay (--relay).
IFS=, read -r -a swarms <<< "${RT_SWARMS:-24 ring,48 ring,48 ring-traj,56 ring,56 ring-traj,64 ring,64 ring-traj,64 ring-relay,80 ring-relay,96 ring-relay,64 truering,96 truering}"
for spec in "${swarms[@]}"; do
  set -- $spec
  n=$1
  python3 "$SRC/bench/make_swarm.py" "$n" 20 "$WORK/n$n$2.yaml" $([[ "$2" = truering* ]] && echo --no-avoidance --no-election) \
    $([[ "$2" = *-traj ]] && echo --trajectory)
  start=$(date +%s.%N)
  set +e
  # skein run's own choice of configuration (process.hpp: slower heartbeats beyond 64 vehicles)
  env -u CYCLONEDDS_URI "$BIN/skein" run "$WORK/n$n$2.yaml" --mode realtime --speed 1 --domain "$(skein_domain 2)" --out "$WORK/n$n$2" -q --force --presence-timeout 120 \
    $([[ "$2" = *-relay ]] && echo --relay)
  rc=$?
  set -e
  cpu=$(ps -o cputime= $$ >/dev/null; echo)
  python3 - "$WORK/n$n$2" "$n" "$2" "$rc" <<'PY'
import glob, re, sys, json
d, n, graph, rc = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
missed = steps = 0
cpu, rss = [], []
for f in glob.glob(d + "/logs/agent-*.log"):
    t = open(f).read()
    m = re.search(r"done: (\d+) steps; missed deadlines (\d+)", t)
    if m:
        steps += int(m.group(1)); missed += int(m.group(2))
    m = re.search(r"= ([\d.]+) ms per wall s; max rss ([\d.]+) MB", t)
    if m:
        cpu.append(float(m.group(1))); rss.append(float(m.group(2)))
rss.sort()
s = json.load(open(d + "/summary.json")) if rc in (0, 1) else None
lat = s["link"]["topics"][0]["latency_us"] if s else {}
print(f"  N={n:3d} {graph:13s}: exit {rc}, missed {missed} of {steps} deadlines ({100.0 * missed / max(1, steps):.2f}%),"
      f" criteria {'pass' if s and s['pass'] else 'FAIL'}; cpu per agent {sum(cpu) / max(1, len(cpu)):.1f} ms per s;"
      f" rss median {rss[len(rss) // 2] if rss else float('nan'):.1f} MB max {rss[-1] if rss else float('nan'):.1f} MB;"
      f" monitor's state latency p50 {lat.get('p50', float('nan')):.0f} us p99 {lat.get('p99', float('nan')):.0f} us")
try:
    t = open(d + "/logs/relay.log").read()
    m = re.search(r"done: (\d+) states relayed in (\d+) batches.*held p50 (\S+) us, p99 (\S+) us", t)
    c = re.search(r"= ([\d.]+) ms per wall s; max rss", t)
    if m:
        print(f"         relay: {m.group(1)} states in {m.group(2)} batches, held p50 {m.group(3)} us p99 {m.group(4)} us,"
              f" cpu {c.group(1) if c else '?'} ms per s")
except OSError:
    pass
PY
done
fi

if want 4; then
echo "== 4. lockstep speed, under the scheduling policy lockstep uses (batch) and the default (normal), alternately"
for s in square_straight ring12_circuit; do
  for round in 1 2 3; do
    for sched in normal batch; do
      start=$(date +%s.%N)
      SKEIN_LOCKSTEP_SCHED=$sched "$BIN/skein" run "$SRC/scenarios/$s.yaml" --mode lockstep --domain "$(skein_domain 3)" --out "$WORK/ls-$s" -q --force
      python3 - "$WORK/ls-$s" "$s" "$sched" "$start" "$round" <<'PY'
import json, re, sys, time
d, s, sched, start, rnd = sys.argv[1:6]
wall = time.time() - float(start)
summary = json.load(open(d + "/summary.json"))
m = re.search(r"lockstep: .*= ([\d.]+) simulated s per wall s; per step: waiting for inputs ([\d.]+) us.*publishing ([\d.]+) us",
              open(d + "/logs/agent-0.log").read())
print(f"  round {rnd} {s:16s} {len(summary['metrics']['followers']) + 1:2d} vehicles, {sched:6s}: {summary['duration_s'] / wall:5.1f}x"
      f" start-up included; flight {m.group(1)}x, the leader waiting {m.group(2)} us and publishing {m.group(3)} us a step")
PY
    done
  done
done
fi

if want 5; then
echo "== 5. DDS Security against plain DDS (the swarm of 2., realtime x1, 20 s; alternately, 3 runs each)"
python3 "$SRC/bench/make_swarm.py" 3 20 "$WORK/sec3.yaml"
"$BIN/skein" keys "$WORK/keys" --scenario "$WORK/sec3.yaml" > /dev/null
for round in 1 2 3; do
  for kind in plain secure; do
    "$BIN/skein" run "$WORK/sec3.yaml" --mode realtime --speed 1 --domain "$(skein_domain 1)" --out "$WORK/sec-$kind-$round" -q \
      $([ $kind = secure ] && echo --secure "$WORK/keys")
    python3 - "$WORK/sec-$kind-$round" "$kind" "$round" <<'PY'
import glob, json, re, sys
d, kind, rnd = sys.argv[1:4]
cpu, rss = [], []
states = next(t for t in json.load(open(d + "/summary.json"))["link"]["topics"] if t["topic"] == "skein_state_*")
p50, p99 = states["latency_us"]["p50"], states["latency_us"]["p99"]
for f in sorted(glob.glob(d + "/logs/agent-*.log")):
    t = open(f).read()
    m = re.search(r"= ([\d.]+) ms per wall s; max rss ([\d.]+) MB", t)
    if m:
        cpu.append(float(m.group(1))); rss.append(float(m.group(2)))
print(f"  {kind:6s} round {rnd}: states to the monitor p50 {p50:4.0f} us p99 {p99:5.0f} us; "
      f"cpu per vehicle {sum(cpu) / len(cpu):5.1f} ms per s (max {max(cpu):5.1f}); max rss {max(rss):5.1f} MB")
PY
  done
done
fi

if want 6; then
echo "== 6. against N: skein sim speed (20 s simulated, one process) and the leader's output in both reference modes"
files=()
for n in 4 12 50 100 200; do
  python3 "$SRC/bench/make_swarm.py" "$n" 20 "$WORK/size$n.yaml"
  files+=("$WORK/size$n.yaml")
  start=$(date +%s.%N)
  "$BIN/skein" sim "$WORK/size$n.yaml" --out "$WORK/sim$n" -q || true
  python3 -c "
import time
wall = time.time() - $start
print('  N=%3d: skein sim 20 s simulated in %6.2f s wall = %7.1f x real time' % ($n, wall, 20.0 / wall))"
done
"$BIN/bench_leader_bytes" --domain "$(skein_domain 4)" "${files[@]}" | python3 -c "
import csv, sys
for r in csv.DictReader(sys.stdin):
    print('  N=%3s leader output: per_follower %3s samples, %8s B/step = %6.2f MB/s;  trajectory 1 sample, %5s B/step = %5.3f MB/s' % (
        r['vehicles'], r['per_follower_samples'], r['per_follower_bytes_per_step'], float(r['per_follower_bytes_per_s']) / 1e6,
        r['trajectory_bytes_per_step'], float(r['trajectory_bytes_per_s']) / 1e6))"
fi

if want 7; then
echo "== 7. one-way latency against Cyclone's own, like with like (50 Hz, 256 B; realtime x1, 20 s; three rounds)"
echo "   ddsperf's one way is half its round trip; skein's is measured at the monitor two ways:"
echo "   arrival (a listener in the receive thread, as ddsperf's listener mode) and take (after"
echo "   the waitset wakes the application thread, as ddsperf's waitset mode); 1 agent alone, 3 at once"
python3 "$SRC/bench/make_swarm.py" 3 20 "$WORK/lat3.yaml"
python3 "$SRC/bench/make_swarm.py" 1 20 "$WORK/lat1.yaml"
bins=("$BIN")
[ -n "${BASELINE_BIN:-}" ] && bins=("$BASELINE_BIN" "$BIN")
for round in 1 2 3; do
  for trigger in listener waitset; do
    ddsperf -i "$(skein_domain 0)" -D 12 pong $trigger > /dev/null 2>&1 &
    pong=$!
    ddsperf -i "$(skein_domain 0)" -D 10 ping 50Hz size 256 $trigger 2>&1 | grep -E ' size 256 ' | tail -5 | python3 -c "
import re, sys
p50, p99 = [], []
for l in sys.stdin:
    m = re.search(r'50% ([\d.]+)us 90% [\d.]+us 99% ([\d.]+)us', l)
    if m: p50.append(float(m.group(1))); p99.append(float(m.group(2)))
print('  round $round ddsperf %-8s         : one way p50 %4.0f us p99 %5.0f us (half the round trip, median of %d one-second windows)' % (
    '$trigger', sorted(p50)[len(p50) // 2] / 2, sorted(p99)[len(p99) // 2] / 2, len(p50)))"
    kill "$pong" 2>/dev/null || true; wait "$pong" 2>/dev/null || true; pong=""
  done
  for b in "${bins[@]}"; do
    for n in 1 3; do
      # A lone leader has no formation to judge (its criteria are null: exit 1); the
      # latencies are in summary.json either way.
      "$b/skein" run "$WORK/lat$n.yaml" --mode realtime --speed 1 --domain "$(skein_domain 1)" --out "$WORK/lat-$round" -q --force || [ $? -eq 1 ]
      label=$([ "$b" = "$BIN" ] && echo "skein" || echo "baseline")
      python3 - "$WORK/lat-$round" "$label" "$round" "$n" <<'PY'
import json, sys
d, label, rnd, n = sys.argv[1:5]
states = next(t for t in json.load(open(d + "/summary.json"))["link"]["topics"] if t["topic"] == "skein_state_*")
who = f"{label} {n} agent{'s' if n != '1' else ' '}"
for how, key in (("arrival", "arrival_latency_us"), ("take   ", "latency_us")):
    l = states[key]
    print(f"  round {rnd} {who}, {how} : one way p50 {l['p50']:4.0f} us p99 {l['p99']:5.0f} us")
PY
    done
  done
done
fi

if want 8; then
echo "== 8. one state sample's hop in parts (bench_hop: skein's type, topic and QoS; 50 Hz, 10 s; three rounds,"
echo "   each with the instance held, as skein writes, and unheld, as it wrote before, alternately)"
for round in 1 2 3 warm; do
  for how in held unheld; do
    [ $round = warm ] && [ $how = unheld ] && continue
    "$BIN/bench_hop" sub --domain "$(skein_domain 1)" --seconds 11 > "$WORK/hop-sub.txt" &
    sub=$!
    sleep 0.5
    # The last round also writes a second sample right after each: its own line only.
    "$BIN/bench_hop" pub --domain "$(skein_domain 1)" --seconds 10 $([ $round = warm ] && echo --twice) \
      $([ $how = unheld ] && echo --unheld) | sed "s/^/  round $round $how: /"
    wait "$sub"
    [ $round = warm ] || sed "s/^/  round $round $how: /" "$WORK/hop-sub.txt"
  done
done
fi

if want 9; then
echo "== 9. what a lockstep step costs: UDP datagrams and CPU (every process, user + system) per step, and the"
echo "   flight's wall time per step; the difference of a 30 s and a 10 s flight (start-up cancels), in a network"
echo "   namespace of this run's own so that its UDP counters count this swarm only (needs root; skipped without)"
ns="skn${SKEIN_SLOT}-cost"
if ip netns add "$ns" 2>/dev/null; then
  trap '[ -n "$pong" ] && kill "$pong" 2>/dev/null; ip netns del "'"$ns"'" 2>/dev/null || true; rm -rf "$WORK"' EXIT
  ip netns exec "$ns" ip link set lo up
  udp() { ip netns exec "$ns" awk '/^Udp:/ { getline; print $2 }' /proc/net/snmp; }
  TIMEFORMAT='%U %S'  # bash's time: user and system CPU of the launcher and every process it waited for
  # SWARMS9="N [make_swarm options],..." replaces the list.
  IFS=, read -r -a swarms <<< "${SWARMS9:-4,4 --trajectory,4 --no-avoidance --no-election,12,12 --trajectory,12 --no-avoidance --no-election}"
  for spec in "${swarms[@]}"; do
    set -- $spec
    for dur in 10 30; do
      python3 "$SRC/bench/make_swarm.py" "$1" "$dur" "$WORK/c.yaml" "${@:2}"
      before=$(udp)
      { time ip netns exec "$ns" "$BIN/skein" run "$WORK/c.yaml" --mode lockstep --domain "$(skein_domain 3)" \
          --out "$WORK/c$dur" -q --force > /dev/null 2>&1 || true; } 2> "$WORK/cpu$dur.txt"
      echo "$(( $(udp) - before )) $(cat "$WORK/cpu$dur.txt")" > "$WORK/c$dur.txt"
    done
    python3 - "$WORK" "$spec" <<'PY'
import glob, re, sys
w, spec = sys.argv[1], sys.argv[2]
def one(dur):
    dg, user, system = open(f"{w}/c{dur}.txt").read().split()
    # the swarm's flight ends with its slowest agent (a leader that reads nothing runs ahead)
    wall = max(float(re.search(r"in ([\d.]+) s wall", open(f).read()).group(1)) for f in glob.glob(f"{w}/c{dur}/logs/agent-*.log"))
    return int(dg), float(user) + float(system), wall
(d1, c1, w1), (d3, c3, w3) = one(10), one(30)
steps = 1000  # 30 s - 10 s at 50 Hz
dg, cpu_us, wall_us = (d3 - d1) / steps, (c3 - c1) / steps * 1e6, (w3 - w1) / steps * 1e6
print(f"  {spec:34s}: {dg:6.1f} datagrams, cpu {cpu_us:6.0f} us ({cpu_us / dg:4.1f} us per datagram), wall {wall_us:5.0f} us"
      f" = {20000 / wall_us:5.1f}x; cpu / (2 cores x wall) = {cpu_us / (2 * wall_us):.2f}")
PY
  done
  ip netns del "$ns"
else
  echo "  skipped: cannot create a network namespace (not root?)"
fi
fi

if want 10; then
secs=${SCALE_S:-20}
threads=${SCALE_THREADS:-$(nproc)}
echo "== 10. scale: skein sim of a level flight, avoidance, safety filter and election on, ${secs} s simulated, no flight.mcap"
scale() {  # N THREADS
  python3 "$SRC/bench/make_swarm.py" "$1" "$secs" "$WORK/scale$1.yaml"
  /usr/bin/time -f "%e %U %S %M" -o "$WORK/time" "$BIN/skein" sim "$WORK/scale$1.yaml" --no-mcap --threads "$2" \
    --out "$WORK/scale$1" --force -q || true
  read -r wall user sys rss < "$WORK/time"
  python3 -c "
n, th, secs, wall, cpu, rss = $1, $2, $secs, $wall, $user + $sys, $rss
steps = round(secs / 0.02) + 1
print('  N=%4d threads %d: %7.2f s wall = %5.2f x real time, CPU %7.2f s = %5.1f us per vehicle-step, peak RSS %5.0f MB'
      % (n, th, wall, secs / wall, cpu, 1e6 * cpu / (n * steps), rss / 1024))"
  rm -rf "$WORK/scale$1"
}
for n in ${SCALE_NS:-10 100 200 500 1000 2000}; do scale "$n" "$threads"; done
for th in 1 2; do scale 1000 "$th"; done
fi

if want 11; then
echo "== 11. latency while the swarm grows: the monitor's take against a bare Cyclone hop (10 s at 50 Hz), alternately"
for n in ${LAT_NS:-1 16 64}; do
  python3 "$SRC/bench/make_swarm.py" "$n" 20 "$WORK/grow$n.yaml" $([ "$n" -gt 1 ] && echo --no-avoidance --no-election)
done
for round in 1 2 3; do
  "$BIN/bench_hop" sub --domain "$(skein_domain 1)" --seconds 11 > "$WORK/hop-sub.txt" &
  sub=$!
  sleep 0.5
  "$BIN/bench_hop" pub --domain "$(skein_domain 1)" --seconds 10 > /dev/null
  wait "$sub"
  read -r hop50 hop99 < <(sed -n 's/^take.*p50 \([0-9.]*\) us p99 \([0-9.]*\) us.*/\1 \2/p' "$WORK/hop-sub.txt")
  echo "  round $round bare hop: take p50 ${hop50} us p99 ${hop99} us"
  for n in ${LAT_NS:-1 16 64}; do
    "$BIN/skein" run "$WORK/grow$n.yaml" --mode realtime --speed 1 --domain "$(skein_domain 1)" --out "$WORK/grow-$n" \
      --presence-timeout 90 --spread "${LAT_SPREAD:-0}" \
      -q --force || [ $? -eq 1 ]
    python3 - "$WORK/grow-$n" "$n" "$round" "$hop50" "$hop99" <<'PY'
import json, sys
d, n, rnd, h50, h99 = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
s = json.load(open(d + "/summary.json"))
l = next(t for t in s["link"]["topics"] if t["topic"] == "skein_state_*")["latency_us"]
print(f"  round {rnd} {n:>3} vehicles: take p50 {l['p50']:5.0f} us ({l['p50'] / h50:4.2f}x the hop), "
      f"p99 {l['p99']:6.0f} us ({l['p99'] / h99:4.2f}x); missed deadlines {sum(o['missed_deadlines'] for o in s.get('overload', []))}")
PY
  done
done
fi
