#!/usr/bin/env bash
# Flies every collision-avoidance case with and without the strategy (skein sim) and draws
# the figures of each pair: both followers' paths in both runs, their distance with the
# safe radius, and the encounter's angles within the caution radius.
# usage: scripts/avoidance_figures.sh [OUT_DIR]   (default runs/avoidance)
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
SRC=$(cd "$(dirname "$0")/.." && pwd)
BIN=${SKEIN_BIN:-$SRC/build/bin}
OUT=${1:-$SRC/runs/avoidance}
for f in "$SRC"/scenarios/avoidance/*_off.yaml; do
  c=$(basename "$f" _off.yaml)
  "$BIN/skein" sim "$SRC/scenarios/avoidance/${c}_off.yaml" --out "$OUT/${c}_off" --force -q || true  # fails on purpose
  "$BIN/skein" sim "$SRC/scenarios/avoidance/$c.yaml" --out "$OUT/$c" --force -q
  "$BIN/skein" plot "$OUT/$c" --with "$OUT/${c}_off" -q
  echo "$c: $(python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['metrics']['min_separation_m']; b=json.load(open(sys.argv[2]))['metrics']['min_separation_m']; print(f'min separation {b:.3f} m without, {a:.2f} m with')" "$OUT/$c/summary.json" "$OUT/${c}_off/summary.json"); figures: $OUT/$c/index.html"
done
