#!/usr/bin/env bash
# Builds skein and flies the default scenario (square formation through 90-degree turns)
# distributed: one skein-agent process per vehicle and a skein-monitor, over Cyclone DDS on
# loopback; then draws the figures. Extra arguments go to `skein run`, for example
#   ./demo.sh --mode realtime --speed 5
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/bootstrap.sh demo  # what building and flying needs, not the test suite's tools
BUILD=${SKEIN_BUILD_DIR:-build}
# An existing build is used as it is configured; a new one is configured for Release.
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
echo "demo: building skein in $BUILD (the first build takes a few minutes on 2 cores)"
cmake --build "$BUILD" -j"$(nproc)" | grep --line-buffered -E '^\[ *[0-9]+%\] (Built target|Linking)' || true
SCENARIO=${SKEIN_DEMO_SCENARIO:-scenarios/square_turns.yaml}
OUT=${SKEIN_DEMO_OUT:-runs/demo}
set +e
"$BUILD/bin/skein" run "$SCENARIO" --out "$OUT" --force --plot "$@"
status=$?
set -e
echo "demo: outputs in $OUT: index.html (figures + summary), timeseries.csv, link.csv, summary.json, logs/"
exit $status
