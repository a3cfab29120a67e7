#!/usr/bin/env bash
# Compares two bench_core binaries the way docs/performance.md does: ROUNDS processes of
# each, alternating A, B, A, B, ...; in every process the minimum over 10 short
# repetitions of each benchmark; then per binary the median and the range over its
# processes. Alternating matters on this VM, whose processes land in a fast or a slow mode
# (docs/performance.md, "How these were measured"). Bounded: ROUNDS x 2 processes.
# usage: bench/compare.sh BENCH_A BENCH_B [ROUNDS (default 8)] [FILTER (default all but the maneuver)]
#   e.g. bench/compare.sh /tmp/old/build/bin/bench_core build/bin/bench_core 12 'Tick'
set -euo pipefail
usage() { sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; }
case "${1:-}" in -h|--help) usage; exit 0 ;; esac
[[ $# -ge 2 ]] || { usage >&2; exit 2; }
A=$1
B=$2
ROUNDS=${3:-8}
FILTER=${4:--Comprehensive}
for bin in "$A" "$B"; do
  [[ -x $bin ]] || { echo "compare.sh: $bin is not an executable" >&2; exit 2; }
done
OUT=$(mktemp /tmp/skein-compare.XXXXXX)
trap 'rm -f "$OUT"' EXIT
for ((i = 1; i <= ROUNDS; i++)); do
  for tag in A B; do
    bin=$A
    [[ $tag == B ]] && bin=$B
    "$bin" --benchmark_filter="$FILTER" --benchmark_repetitions=10 --benchmark_min_time=0.05 \
      --benchmark_format=csv 2>/dev/null | sed "s/^/$tag,/" >>"$OUT"
  done
  echo "round $i of $ROUNDS" >&2
done
python3 - "$OUT" "$A" "$B" <<'EOF'
import collections, csv, statistics, sys
times = collections.defaultdict(list)  # (tag, benchmark) -> ns of every repetition, in order
for row in csv.reader(open(sys.argv[1])):
    if len(row) < 6 or not row[1].startswith('BM_') or row[1].endswith(('_mean', '_median', '_stddev', '_cv')):
        continue
    times[row[0], row[1][3:]].append(float(row[4]) * {'ns': 1, 'us': 1e3, 'ms': 1e6, 's': 1e9}[row[5]])
# each process wrote 10 repetitions in a row: its figure is their minimum
best = collections.defaultdict(dict)
for (tag, name), t in times.items():
    best[tag][name] = [min(t[i:i + 10]) for i in range(0, len(t), 10)]
print(f"A = {sys.argv[2]}\nB = {sys.argv[3]}\n")
print(f"{'benchmark':40s} {'A median (range)':>26s} {'B median (range)':>26s}  B/A")
for name in best['A']:
    a, b = best['A'][name], best['B'].get(name, [])
    if not b:
        continue
    f = lambda v: f"{statistics.median(v):.0f} ({min(v):.0f}-{max(v):.0f})"
    print(f"{name:40s} {f(a):>26s} {f(b):>26s}  {statistics.median(b) / statistics.median(a):.2f}")
print("\nns, the minimum of 10 repetitions per process, over", len(next(iter(best['A'].values()))), "processes each")
EOF
