#!/usr/bin/env bash
# The readers of tests/tools/mcap, installed from its lock file when any is missing.
set -euo pipefail
cd "$(dirname "$0")"
for p in @mcap/core @mcap/support @foxglove/omgidl-parser @foxglove/omgidl-serialization @foxglove/rosmsg @foxglove/rosmsg2-serialization; do
  if [ ! -d "node_modules/$p" ]; then
    # One install at a time: tests running side by side share this folder.
    exec 9>".install.lock"
    flock 9
    [ -d "node_modules/$p" ] || npm ci --no-audit --no-fund --loglevel=error
    exit 0
  fi
done
