#!/usr/bin/env bash
# The separation property (tests/test_avoidance_property.cpp) in full: every family, on the
# ideal network and under each network model, and the table of docs/avoidance.md ("The
# property test") from the cases' own lines. "Inside" is the flight up to its first
# excursion from the filter's conditions (a fallback, or a neighbour staler than
# safety.max_age_s); "closest inside" the closest approach before it. Bounded: CASES cases per network (default
# 520), two shards at a time.
#
#   scripts/separation_property.sh [BUILD_BIN] [NETWORKS...]
#     BUILD_BIN  default build/bin
#     NETWORKS   default: ideal delay200 delay500 delay1000 bursty30 bursty60
#   CASES=N      cases per network (the suite flies 520 on the ideal network)
#   OUT=DIR      where the raw lines go (default runs/separation_property)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/bin}
shift || true
nets=("$@")
[ ${#nets[@]} -gt 0 ] || nets=(ideal delay200 delay500 delay1000 bursty30 bursty60)
cases=${CASES:-520}
out=${OUT:-runs/separation_property}
mkdir -p "$out"
[ -x "$bin/test_avoidance_property" ] || { echo "error: $bin/test_avoidance_property not built" >&2; exit 2; }
for net in "${nets[@]}"; do
  start=$(date +%s)
  echo "$net: $cases cases ..." >&2
  pids=()
  for shard in 0 1 2 3; do
    (
      [ "$net" = ideal ] || export SKEIN_PROPERTY_NETWORK=$net
      SKEIN_PROPERTY_CASES=$cases GTEST_TOTAL_SHARDS=4 GTEST_SHARD_INDEX=$shard \
        "$bin/test_avoidance_property" > "$out/$net.$shard.log" 2>&1 || true
    ) &
    pids+=($!)
    if [ $shard = 1 ]; then wait "${pids[@]}"; pids=(); fi
  done
  wait "${pids[@]}"
  grep -h '^separation-case:' "$out/$net".?.log | sed "s/^/net=$net /" > "$out/$net.cases"
  grep -h 'FAILED  \]' "$out/$net".?.log | sort -u > "$out/$net.failed" || true
  echo "$net: $(wc -l < "$out/$net.cases") cases in $(( $(date +%s) - start )) s, $(grep -c '' "$out/$net.failed" || true) failed" >&2
done
python3 - "$out" "${nets[@]}" <<'PY'
import sys, collections, statistics
out, nets = sys.argv[1], sys.argv[2:]
print("| network | family | flown (refused) | inside all flight | breaches inside | closest inside | with an excursion (median first at) | closest overall | unprotected < 1 m | steady at their slots | end at their slots (of the unprotected's) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
ends = {}
for net in nets:
    rows = collections.defaultdict(list)
    for line in open(f"{out}/{net}.cases"):
        kv = dict(f.split("=", 1) for f in line.split()[1:] if "=" in f)
        rows[kv["family"]].append(kv)
    for fam in ("legacy", "crossing", "circle", "squeeze", "tight"):
        r = rows.get(fam, [])
        flown = [x for x in r if "refused" not in x]
        whole = sum(1 for x in flown if x["inside"] == "1")
        excursions = [float(x["inside_until_s"]) for x in flown if x["inside"] == "0"]
        breaches = sum(1 for x in flown if float(x["closest_inside"]) < 1.0)
        ci = min((float(x["closest_inside"]) for x in flown), default=float("nan"))
        co = min((float(x["on"]) for x in flown), default=float("nan"))
        threats = sum(1 for x in flown if float(x["off"]) < 1.0)
        slots = sum(1 for x in flown if x["steady"] != "nan" and float(x["steady"]) <= 0.05)
        # Liveness: the flights whose unprotected twin ends within 5 cm of its slots, and of
        # those, how many end there protected too (the largest error over the last second).
        able = [x for x in flown if float(x["end_off"]) <= 0.05]
        made = sum(1 for x in able if float(x["end"]) <= 0.05)
        e = ends.setdefault(net, [0, 0])
        e[0] += made
        e[1] += len(able)
        med = f" ({statistics.median(excursions):.1f} s)" if excursions else ""
        print(f"| {net} | {fam} | {len(flown)} ({len(r) - len(flown)}) | {whole} | {breaches} | {ci:.3f} m | {len(excursions)}{med} | "
              f"{co:.3f} m | {threats} | {slots} | {made} ({len(able)}) |")
print()
for net, (made, able) in ends.items():
    print(f"- {net}: {made} of {able} flights end at their slots ({100.0 * made / max(able, 1):.1f} %)")
PY
