#!/usr/bin/env bash
# skein's MCAP files read by an independent reader: tests/test_mcap writes its sample with
# each chunk compression (zstd, lz4, none), and
# @mcap/core (installed here from the lock file, tests/tools/mcap) reads it through the
# indexes and as a CRC-checked stream (read.cjs says what it checks).
# usage: mcap_reader.sh BUILD_BIN_DIR
set -euo pipefail
BIN=${1:?usage: $0 BUILD_BIN_DIR}
HERE=$(cd "$(dirname "$0")/mcap" && pwd)
command -v node >/dev/null || { echo "SKIP: no node (scripts/bootstrap.sh installs nodejs)"; exit 77; }
"$HERE/install.sh"
WORK=$(mktemp -d /tmp/skein-mcap.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
SKEIN_MCAP_SAMPLE="$WORK/sample" "$BIN/test_mcap" --gtest_filter='*TheFrame*' >"$WORK/gtest.log" 2>&1 ||
  { cat "$WORK/gtest.log"; exit 1; }
for c in zstd lz4 none; do
  echo "$c:"
  node "$HERE/read.cjs" "$WORK/sample-$c.mcap"
done
