#!/usr/bin/env bash
# A seeded chaos campaign: N real-time flights of one scenario (default the square circuit
# at x8), each with one random SIGKILL (a follower, the leader or the monitor, at a random
# flight time between 10 s and 80 % of the flight). Each run must keep the minimum
# separation, write complete, whole outputs, report its fault (vehicle_lost, leader_change,
# monitor_restart) and leave no process behind. Bounded: one flight at a time, each bounded
# by its duration. Usage:
#   scripts/chaos.sh [--runs N] [--seed S] [--scenario FILE] [--speed X] [--out DIR]
# Exit 0 when every run held, 1 otherwise. The suite runs 3 (tests/integration/chaos.sh);
# docs/faults.md reports a full campaign.
set -euo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
BIN=${SKEIN_BIN:-$SRC/build/bin}
runs=20 seed=1 speed=8 scenario=$SRC/scenarios/square_turns.yaml out=$SRC/runs/chaos
while [ $# -gt 0 ]; do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --scenario) scenario=$2; shift 2 ;;
    --speed) speed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n 2,11p "$0"; exit 0 ;;
    *) echo "chaos.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
source "$SRC/scripts/slot.sh" >/dev/null
mkdir -p "$out"
duration=$(python3 -c "import sys,re; print(re.search(r'^duration_s: *([0-9.]+)', open(sys.argv[1]).read(), re.M).group(1))" "$scenario")
plan=$(python3 - "$seed" "$runs" "$duration" "$scenario" <<'PY'
import random, re, sys
seed, runs, duration, path = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
ids = [int(m) for m in re.findall(r"\{id: *(\d+)", open(path).read())]
rng = random.Random(seed)
for i in range(runs):
    who = rng.choice(["leader", "follower", "follower", "monitor"])
    target = {"leader": "0", "monitor": "monitor", "follower": str(rng.choice([i for i in ids if i != 0]))}[who]
    print(f"{target}@{rng.uniform(10, 0.8 * duration):.1f}")
PY
)
failed=0 i=0
for kill in $plan; do
  i=$((i + 1))
  d="$out/run-$i"
  rm -rf "$d"
  set +e
  setsid --wait "$BIN/skein" run "$scenario" --mode realtime --speed "$speed" --domain "$(skein_domain 5)" \
    --kill "$kill" --out "$d" --force -q > "$d.log" 2>&1
  rc=$?
  set -e
  left=$(pgrep -f -- "--domain $(skein_domain 5)( |$)" || true)  # checked, never killed by name
  [ -z "$left" ] || { echo "FAIL: run $i left processes behind: $left"; failed=$((failed + 1)); }
  if python3 - "$d" "$kill" "$rc" <<'PY'
import csv, json, sys
d, kill, rc = sys.argv[1], sys.argv[2], int(sys.argv[3])
s = json.load(open(d + "/summary.json"))
header, *rows = list(csv.reader(open(d + "/timeseries.csv")))
assert len(rows) == s["steps"] and all(len(r) == len(header) for r in rows), "incomplete output"
sep = s["metrics"]["min_separation_m"]
assert sep >= 1.0, f"separation {sep:.3f} m"
kinds = {f["kind"] for f in s["faults"]}
who = kill.split("@")[0]
want = {"monitor": "monitor_restart", "0": "leader_change"}.get(who, "vehicle_lost")
assert want in kinds, (want, s["faults"])
assert rc in (0, 1), f"exit {rc}"
print(f"ok: kill {kill}: {want}, separation {sep:.2f} m, exit {rc}")
PY
  then :; else echo "FAIL: run $i (kill $kill): see $d and $d.log"; failed=$((failed + 1)); fi
done
echo "chaos: $i runs, $failed failed (seed $seed)"
[ $failed -eq 0 ]
