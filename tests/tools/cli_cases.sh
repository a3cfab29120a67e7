#!/usr/bin/env bash
# Every program's command line, case by case: the exit status and the message that names
# the offending token: unknown commands and options with a suggestion, NaN and
# out-of-range numbers, --version, output folders that hold a run (--force), and scenario
# paths that are not regular files. Nothing here touches the network.
set -uo pipefail
BIN=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "$0")/../.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
S="$SRC/scenarios/square_straight.yaml"
failures=0
# expect STATUS REGEX COMMAND...: the command's status and its output (both streams).
expect() {
  local want=$1 re=$2
  shift 2
  local out rc
  out=$(timeout 20 "$@" 2>&1 < /dev/null)
  rc=$?
  if [ "$rc" != "$want" ] || ! grep -qE -- "$re" <<< "$out"; then
    echo "FAIL: $* -> exit $rc (want $want), output: $(head -c 300 <<< "$out")"
    failures=$((failures + 1))
  else
    echo "ok: exit $rc: $*"
  fi
}
expect 2 "unknown command 'simm' \(did you mean 'sim'\?\)" "$BIN/skein" simm "$S"
expect 2 "unknown option '--outt' \(did you mean '--out'\?\)" "$BIN/skein" sim "$S" --outt x
expect 2 "unknown option '--scenarioo' \(did you mean '--scenario'\?\)" "$BIN/skein-agent" --scenarioo "$S" --id 1
expect 2 "unknown option '--silentafter'" "$BIN/skein-monitor" --scenario "$S" --silentafter 1
expect 2 "--speed: expected a finite number, got 'nan'" "$BIN/skein-agent" --scenario "$S" --id 1 --speed nan
expect 2 "--speed: expected a finite number, got 'inf'" "$BIN/skein" run "$S" --speed inf
expect 2 "--start-delay: expected a finite number, got 'nan'" "$BIN/skein-agent" --scenario "$S" --id 0 --start-delay nan
expect 2 "--presence-timeout: expected a finite number" "$BIN/skein-monitor" --scenario "$S" --presence-timeout nan
expect 2 "--speed: '0' is outside \(0, 1000\]" "$BIN/skein" run "$S" --speed 0
expect 2 "--from: expected a finite number, got 'nan'" "$BIN/skein-agent" --scenario "$S" --id 1 --rejoin --from 1,nan,3
expect 2 "--delay-ms: expected a finite number" "$BIN/skein-netem" --delay-ms nan
expect 2 "--domain" "$BIN/skein-agent" --scenario "$S" --id 1 --domain 999
expect 2 "--security: .*/nokeys/identity_ca.pem: missing" "$BIN/skein-agent" --scenario "$S" --id 1 --security "$WORK/nokeys"
expect 2 "--secure: Directory does not exist" "$BIN/skein" run "$S" --secure "$WORK/nokeys"
expect 2 "--scenario is required" "$BIN/skein" keys "$WORK/k"
# CLI11's own refusals carry the same prefix and a suggestion.
expect 2 "^error: --mode: reltime not in \{lockstep,realtime\} \(did you mean 'realtime'\?\)" "$BIN/skein" run "$S" --mode reltime
# Options that would be accepted and do nothing are refused, naming the range.
expect 2 "^error: --speed: lockstep runs as fast as the processes go" "$BIN/skein" run "$S" --speed 4
expect 2 "^error: --kill 1@500: 500 s is outside the flight, \[0, 70\) s" "$BIN/skein" run "$S" --mode realtime --kill 1@500
expect 2 "^error: --restart 2@70: 70 s is outside the flight" "$BIN/skein" run "$S" --mode realtime --restart 2@70
for p in skein skein-agent skein-monitor skein-netem; do
  expect 0 "^skein [0-9]+\.[0-9]+\.[0-9]+ \(git [0-9a-f]+|unknown\)" "$BIN/$p" --version
  expect 0 "Usage" "$BIN/$p" --help
done
# Output folders: a previous run is kept unless --force; a file or a foreign folder never cleared.
expect 0 "" "$BIN/skein" sim "$S" --out "$WORK/o" -q
expect 2 "not empty \(a previous run or sweep\?\): pass --force" "$BIN/skein" sim "$S" --out "$WORK/o" -q
touch "$WORK/o/stale.png"
expect 0 "" "$BIN/skein" sim "$S" --out "$WORK/o" -q --force
[ ! -e "$WORK/o/stale.png" ] || { echo "FAIL: --force left the previous run's figure"; failures=$((failures + 1)); }
mkdir -p "$WORK/mine" && touch "$WORK/mine/thesis.tex"
expect 2 "does not look like a skein run or sweep folder: not cleared" "$BIN/skein" sim "$S" --out "$WORK/mine" -q --force
[ -e "$WORK/mine/thesis.tex" ] || { echo "FAIL: --force emptied a folder that was not a run"; failures=$((failures + 1)); }
touch "$WORK/file"
expect 2 "exists and is not a folder" "$BIN/skein" sim "$S" --out "$WORK/file" -q
expect 2 "already holds a run's timeseries.csv: pass --force" "$BIN/skein-monitor" --scenario "$S" --out "$WORK/o"
# Scenario paths: only regular files are read.
expect 2 "/dev/zero: not a regular file" "$BIN/skein" validate /dev/zero
mkfifo "$WORK/fifo.yaml"
expect 2 "fifo.yaml: not a regular file" "$BIN/skein" validate "$WORK/fifo.yaml"
sed "s/^name: .*/name: ..\/..\/x/" "$S" > "$WORK/escape.yaml"
expect 2 "escape.yaml:1:7: name: must be 1-64 letters" "$BIN/skein" sim "$WORK/escape.yaml" -q
[ ! -e "$SRC/../x" ] && [ ! -e "runs/../../x" ] || { echo "FAIL: a scenario name escaped the output folder"; failures=$((failures + 1)); }
echo "cli_cases: $failures failure(s)"
[ $failures -eq 0 ]
