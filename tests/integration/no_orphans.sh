#!/usr/bin/env bash
# `skein run` stopped by SIGINT leaves no process behind and the monitor's outputs hold the
# flight so far; `skein run` killed outright (SIGKILL) leaves none behind either.
source "$(dirname "$0")/lib.sh"
s="$SRC/scenarios/square_straight.yaml"
for how in INT KILL; do
  domain=$(skein_domain $([ $how = INT ] && echo 6 || echo 7))
  "$BIN/skein" run "$s" --mode realtime --speed 1 --domain $domain --out "$WORK/$how" -q > "$WORK/$how.out" 2>&1 &
  run=$!
  PIDS+=($run)
  for _ in $(seq 100); do
    [ "$(survivors $domain | wc -l)" -ge 5 ] && [ -f "$WORK/$how/link.csv" ] && \
      [ "$(wc -l < "$WORK/$how/link.csv")" -gt 20 ] && break
    sleep 0.1
  done
  [ "$(survivors $domain | wc -l)" -ge 5 ] || fail "$how: the swarm did not start"
  kill -$how $run
  set +e; wait_for $run 30; rc=$?; set -e
  for _ in $(seq 50); do [ -z "$(survivors $domain)" ] && break; sleep 0.1; done
  left=$(survivors $domain)
  [ -z "$left" ] || fail "$how: left behind: $(ps -o pid,args -p $(echo $left | tr ' ' ,))"
  if [ $how = INT ]; then
    [ $rc -eq 130 ] || fail "SIGINT: exit $rc, expected 130"
    [ -s "$WORK/$how/summary.json" ] || fail "SIGINT: no summary.json"
    grep -q '"outcome": "stopped"' "$WORK/$how/summary.json" || fail "SIGINT: the summary is not labelled stopped"
    head -n 1 "$WORK/$how/summary.txt" | grep -q ": STOPPED (" || fail "SIGINT: summary.txt says $(head -n 1 "$WORK/$how/summary.txt")"
    rows=$(($(wc -l < "$WORK/$how/timeseries.csv") - 1))
    [ $rows -gt 20 ] || fail "SIGINT: only $rows rows"
    pass "SIGINT: exit 130, nothing left, $rows rows and a STOPPED summary kept"
  else
    pass "SIGKILL of the launcher: nothing left"
  fi
done
