#!/usr/bin/env bash
# A run folder's flight.mcap checked by the independent readers (flight.cjs and ros2.cjs say
# what: its payloads against the IDL and the CSV, and against ros2/skein_msgs):
#   check_flight.sh RUN_DIR SCENARIO_FILE
# Installs the readers from the lock file on first use; exit 77 (skip) without node.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
SRC=$(cd "$HERE/../../.." && pwd)
command -v node >/dev/null || { echo "SKIP: no node (scripts/bootstrap.sh installs nodejs)"; exit 77; }
"$HERE/install.sh"
# The shipped layout names the default scenario's vehicles (0-3): checked on its flights.
layout=()
grep -q "^name: square_turns" "$2" && layout=("$SRC/docs/lichtblick-layout.json")
node "$HERE/flight.cjs" "$1" "$SRC/idl/skein.idl" "$2" "${layout[@]}"
node "$HERE/ros2.cjs" "$1" "$SRC/ros2/skein_msgs/msg" "$SRC/idl/skein.idl"
