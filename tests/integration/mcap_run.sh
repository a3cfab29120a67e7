#!/usr/bin/env bash
# skein run's flight.mcap, written by the monitor from the serialized samples as they came
# off the wire, read by independent readers and held to the run's timeseries.csv
# (tests/tools/mcap/flight.cjs): the default scenario in lockstep, in the O(1) reference
# mode, and in real time (where the CSV's dead-reckoned cells are told apart by link.csv).
source "$(dirname "$0")/lib.sh"
CHECK="$SRC/tests/tools/mcap/check_flight.sh"
command -v node >/dev/null || { echo "SKIP: no node"; exit 77; }
s="$SRC/scenarios/square_turns.yaml"
{ cat "$s"; printf 'controller:\n  reference_mode: trajectory\n'; } >"$WORK/traj.yaml"
for case in lockstep:$s:0 lockstep:$WORK/traj.yaml:1 realtime:$s:2; do
  IFS=: read -r mode file n <<<"$case"
  out="$WORK/run-$n"
  extra=()
  [ "$mode" = realtime ] && extra=(--speed 4)
  "$BIN/skein" run "$file" --mode "$mode" "${extra[@]}" --domain "$(skein_domain "$n")" --out "$out" -q \
    || fail "$mode $(basename "$file"): skein run exited $? (logs: $out/logs)"
  "$CHECK" "$out" "$file" || fail "$mode $(basename "$file"): flight.mcap"
  pass "$mode $(basename "$file"): flight.mcap decoded and equal to timeseries.csv"
done
