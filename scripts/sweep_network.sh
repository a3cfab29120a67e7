#!/usr/bin/env bash
# The shipped network sweeps (docs/network.md), in full: the four-way swap through the
# centre (collision avoidance) and the square circuit in 5 m/s of wind with light
# turbulence and 2 cm GNSS, over one-way delay 0-1000 ms (and 1.5-3 s for the swap) and
# bursty loss 0-60 % (mean burst 5 samples), 3 seeds, consensus and delay compensation on
# and off. About 3 minutes on 2 cores. Usage: scripts/sweep_network.sh [OUT_DIR]
set -euo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
BIN=${SKEIN_BIN:-$SRC/build/bin}
OUT=${1:-$SRC/runs/sweeps}
mkdir -p "$OUT"
common=(--loss 0,0.1,0.2,0.3,0.45,0.6 --burst 5 --seeds 3 --consensus on,off --compensation on,off)
"$BIN/skein" sweep "$SRC/scenarios/avoidance/four_swap.yaml" --delay-ms 0,100,200,300,500,750,1000,1500,2000,3000 \
  "${common[@]}" --out "$OUT/four_swap" || true
"$BIN/skein" sweep "$SRC/scenarios/weather/wind_045_light.yaml" --delay-ms 0,100,200,300,500,750,1000 \
  "${common[@]}" --out "$OUT/wind_045_light" || true
echo "sweeps: $OUT/four_swap/index.html, $OUT/wind_045_light/index.html"
