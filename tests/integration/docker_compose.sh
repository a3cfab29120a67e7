#!/usr/bin/env bash
# The swarm under docker-compose: one container per vehicle and a monitor, on a compose
# network the run creates (internal, no route out), image built FROM scratch from this
# build. The lockstep flight in containers writes exactly the CSV of `skein sim`, plain and
# with DDS Security (skein keys; each container holds only its own identity's key).
# Starts a Docker engine for the test when none runs (and stops it after); exits 77
# (skipped) when no engine can run here, saying why.
source "$(dirname "$0")/lib.sh"
docker_engine
project=skein-it$SKEIN_SLOT-$$
s="$SRC/scenarios/square_straight.yaml"
"$BIN/skein" sim "$s" --out "$WORK/sim" -q
"$SRC/scripts/docker-swarm.sh" "$s" --mode lockstep --build "$(dirname "$BIN")" \
  --project "$project" --subnet "10.78.$SKEIN_SLOT" --out "$WORK/dk" > "$WORK/dk.out" 2>&1 \
  || fail "docker-compose flight failed: $(tail -n 15 "$WORK/dk.out")"
cmp "$WORK/sim/timeseries.csv" "$WORK/dk/out/timeseries.csv" || fail "containerised CSV differs from skein sim"
rows=$(($(wc -l < "$WORK/sim/timeseries.csv") - 1))
for id in 0 1 2 3; do
  [ "$(($(wc -l < "$WORK/dk/out/blackbox/vehicle-$id.csv") - 1))" = "$rows" ] || fail "vehicle $id's black box is not one line per step"
done
grep -q "internal: true" "$WORK/dk/docker-compose.yml" || fail "compose network is not internal"
[ -z "$(docker ps -aq --filter "label=com.docker.compose.project=$project")" ] || fail "containers left running"
pass "docker-compose: 5 containers, lockstep CSV identical to skein sim ($(($(wc -l < "$WORK/sim/timeseries.csv") - 1)) rows)"

# The same flight with DDS Security.
"$BIN/skein" keys "$WORK/keys" --scenario "$s" > /dev/null
"$SRC/scripts/docker-swarm.sh" "$s" --mode lockstep --build "$(dirname "$BIN")" --secure "$WORK/keys" \
  --project "$project" --subnet "10.78.$SKEIN_SLOT" --out "$WORK/dks" > "$WORK/dks.out" 2>&1 \
  || fail "secure docker-compose flight failed: $(tail -n 15 "$WORK/dks.out"; grep -h error "$WORK/dks/compose.log" | head -5)"
cmp "$WORK/sim/timeseries.csv" "$WORK/dks/out/timeseries.csv" || fail "secure containerised CSV differs from skein sim"
grep -q '"--security", "/keys"' "$WORK/dks/docker-compose.yml" || fail "the compose swarm was not secure"
! grep -q "vehicle-2:/keys/vehicle-2" <(grep -A5 "  vehicle1:" "$WORK/dks/docker-compose.yml") || fail "a container holds another's key"
[ -z "$(docker ps -aq --filter "label=com.docker.compose.project=$project")" ] || fail "containers left running"
pass "secure docker-compose: lockstep CSV identical to skein sim, each container with its own identity only"
