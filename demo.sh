#!/usr/bin/env bash
# Builds skein and flies the default scenario (square formation through 90-degree turns).
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/bootstrap.sh
BUILD=${SKEIN_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j"$(nproc)" >/dev/null
SCENARIO=${1:-scenarios/square_turns.yaml}
OUT=${2:-runs/demo}
set +e
"$BUILD/bin/skein" sim "$SCENARIO" --out "$OUT"
status=$?
set -e
echo "demo: outputs in $OUT (timeseries.csv, summary.json)"
exit $status
