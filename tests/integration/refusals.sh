#!/usr/bin/env bash
# A second process claiming an id already taken, and a process flying a different scenario
# file (hash), are each refused with a clear message and exit status 2; the first process
# is unaffected. Two runs on one domain: one flies. A busy --http port: refused at once.
source "$(dirname "$0")/lib.sh"
s="$SRC/scenarios/square_straight.yaml"
"$BIN/skein-agent" --scenario "$s" --id 1 --domain "$(skein_domain 5)" --presence-timeout 30 > "$WORK/first.log" 2>&1 &
PIDS+=($!)
first=$!
sleep 1
set +e
"$BIN/skein-agent" --scenario "$s" --id 1 --domain "$(skein_domain 5)" --presence-timeout 20 > "$WORK/dup.log" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "duplicate id: exit $rc, expected 2 ($(cat "$WORK/dup.log"))"
grep -q "refused: vehicle id 1 is already claimed by vehicle 1 (pid $first" "$WORK/dup.log" \
  || fail "duplicate id: unclear message: $(cat "$WORK/dup.log")"
pass "duplicate id: $(grep refused "$WORK/dup.log" | sed 's/^[^ ]* //')"

sed 's/^name: .*/&  # edited copy/' "$s" > "$WORK/other.yaml"
set +e
"$BIN/skein-agent" --scenario "$WORK/other.yaml" --id 2 --domain "$(skein_domain 5)" --presence-timeout 20 > "$WORK/hash.log" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "hash mismatch: exit $rc, expected 2 ($(cat "$WORK/hash.log"))"
grep -q "refused: vehicle 1 (pid $first.*flies scenario" "$WORK/hash.log" \
  || fail "hash mismatch: unclear message: $(cat "$WORK/hash.log")"
pass "scenario mismatch: $(grep refused "$WORK/hash.log" | sed 's/^[^ ]* //')"
kill -0 "$first" || fail "the first process did not survive"
kill "$first"; wait_for "$first" 10 || true

# A second swarm on a busy domain: its agents are refused and its monitor does not record
# the first swarm's flight; whichever notices first names the first swarm's processes (the
# monitor: "busy"; an agent: the id "already claimed" by the first swarm's pid); the run
# exits 2 and says REFUSED.
d=$(skein_domain 6)
"$BIN/skein" run "$s" --mode realtime --speed 1 --domain $d --out "$WORK/busy1" -q > "$WORK/busy1.out" 2>&1 &
PIDS+=($!)
busy=$!
# (until the first swarm flies: its monitor has recorded rows)
for _ in $(seq 300); do [ "$( (cat "$WORK/busy1/timeseries.csv" 2>/dev/null || true) | wc -l)" -gt 10 ] && break; sleep 0.1; done
set +e
"$BIN/skein" run "$s" --mode realtime --speed 1 --domain $d --out "$WORK/busy2" -q --presence-timeout 10 > "$WORK/busy2.out" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "busy domain: exit $rc, expected 2 ($(cat "$WORK/busy2.out"))"
named=$(grep -ho "DDS domain $d is busy: .*vehicle [0-9] (pid [0-9]* on [^)]*)\|already claimed by vehicle [0-9] (pid [0-9]* on [^)]*)" \
  "$WORK/busy2/logs/"*.log | head -n 1 || true)
[ -n "$named" ] || fail "busy domain: nobody named the other swarm: $(tail -n 3 "$WORK/busy2/logs/"*.log; cat "$WORK/busy2.out")"
rows=$( (cat "$WORK/busy2/timeseries.csv" 2>/dev/null || true) | wc -l)
[ "$rows" -le 1 ] || fail "busy domain: the second monitor recorded $((rows - 1)) rows of the first swarm"
if [ -s "$WORK/busy2/summary.txt" ]; then
  head -n 1 "$WORK/busy2/summary.txt" | grep -q ": REFUSED (" || fail "busy domain: summary says $(head -n 1 "$WORK/busy2/summary.txt")"
fi
# It prints only why: a REFUSED line, no verdict, and only the outputs that exist.
grep -q "^square_straight: REFUSED: " "$WORK/busy2.out" || fail "busy domain: no REFUSED line: $(cat "$WORK/busy2.out")"
! grep -q "FAIL\|= null" "$WORK/busy2.out" || fail "busy domain: a refused run printed a verdict: $(cat "$WORK/busy2.out")"
# (and, without -q, only the outputs that exist)
set +e
"$BIN/skein" run "$s" --mode realtime --speed 1 --domain $d --out "$WORK/busy3" --presence-timeout 10 > "$WORK/busy3.out" 2>&1
set -e
listed=$(sed -n 's/^outputs: .*(\(.*\))$/\1/p' "$WORK/busy3.out")
[ -n "$listed" ] || fail "busy domain: no outputs line: $(cat "$WORK/busy3.out")"
for f in ${listed//,/ }; do [ -e "$WORK/busy3/$f" ] || fail "busy domain: outputs lists $f, which is not there"; done
pass "busy domain: exit 2, REFUSED; $(cut -c1-110 <<< "$named")"
kill -INT "$busy"; wait_for "$busy" 20 || true

# Two runs started at the same moment on one domain: the run started first flies whole and
# the other is refused whole, saying only why (the rule of who is earlier compares the
# runs' starts before the processes').
d=$(skein_domain 9)
sed -e 's/^duration_s: .*/duration_s: 20/' -e '/max_waypoint_miss_m/d' "$s" > "$WORK/short.yaml"
"$BIN/skein" run "$WORK/short.yaml" --mode realtime --speed 4 --domain $d --out "$WORK/twin1" -q > "$WORK/twin1.out" 2>&1 &
t1=$!
"$BIN/skein" run "$WORK/short.yaml" --mode realtime --speed 4 --domain $d --out "$WORK/twin2" -q > "$WORK/twin2.out" 2>&1 &
t2=$!
PIDS+=($t1 $t2)
set +e
wait_for $t1 90; r1=$?
wait_for $t2 90; r2=$?
set -e
flew=0 refused=0
for i in 1 2; do
  r=$([ $i = 1 ] && echo $r1 || echo $r2)
  if [ "$r" = 2 ]; then
    refused=$((refused + 1))
    grep -q "REFUSED: " "$WORK/twin$i.out" || fail "twins: run $i refused without saying why: $(cat "$WORK/twin$i.out")"
    ! grep -q "FAIL\|= null" "$WORK/twin$i.out" || fail "twins: the refused run $i printed a verdict"
  elif [ "$r" -le 1 ]; then
    flew=$((flew + 1))
  fi
done
[ $flew = 1 ] && [ $refused = 1 ] || fail "twins: $flew flew and $refused were refused (exits $r1, $r2): $(cat "$WORK"/twin*.out)"
pass "two runs started at once on one domain: one flew, one was refused with its reason"

# A busy --http port: refused before anything starts (exit 2 within a second, naming the
# port), no folder left.
PORT=$((18200 + SKEIN_SLOT))
python3 -c "import socket,sys,time; s=socket.socket(); s.bind(('127.0.0.1',$PORT)); s.listen(1); print('held', flush=True); time.sleep(30)" > "$WORK/holder.out" &
PIDS+=($!)
for _ in $(seq 50); do grep -q held "$WORK/holder.out" && break; sleep 0.1; done
t0=$(date +%s.%N)
set +e
"$BIN/skein" run "$s" --http "$PORT" --domain "$(skein_domain 5)" --out "$WORK/busy-http" > "$WORK/http.log" 2>&1
rc=$?
set -e
took=$(python3 -c "import time; print(round(time.time() - $t0, 2))")
[ $rc -eq 2 ] || fail "busy --http port: exit $rc, expected 2 ($(cat "$WORK/http.log"))"
grep -q "error: --http $PORT: 127.0.0.1:$PORT cannot be served: Address already in use" "$WORK/http.log" \
  || fail "busy --http port: unclear message: $(cat "$WORK/http.log")"
python3 -c "import sys; sys.exit(0 if $took < 1.0 else 1)" || fail "busy --http port: refused only after $took s"
[ ! -e "$WORK/busy-http" ] || fail "busy --http port: a folder was left"
pass "busy --http port: exit 2 in $took s, $(cut -c1-100 "$WORK/http.log")"
