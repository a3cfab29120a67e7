#!/usr/bin/env bash
# Containers built from source (docker/README.md): the base image made here when no
# registry is reachable (scripts/debian-base.sh: debootstrap, docker import, cached), the
# image built by docker/Dockerfile from this source tree, and the committed
# docker/compose.yaml flown:
#   1. plain, lockstep: PASS, exactly the CSV of skein sim, and `up --abort-on-container-exit`
#      ends with the monitor's exit status;
#   2. with docker/compose.bad-link.yaml (follower 2 receives everything 200 +- 20 ms late,
#      skein-netem in its container), real time at x4: PASS, and follower 2 alone measures
#      the delay on its reference link; beside it the same flight under skein run.
# Prints the time each step took. Uses its own image tag, subnet and compose project.
source "$(dirname "$0")/lib.sh"
docker_engine
[ "$(id -u)" = 0 ] || { echo "SKIP: not root (debootstrap, skein-netem)"; exit 77; }
tag=skein:it$SKEIN_SLOT-$$
project=skein-src$SKEIN_SLOT-$$
export SKEIN_IMAGE=$tag SKEIN_SUBNET=10.80.$SKEIN_SLOT
down() { (cd "$SRC/docker" && docker-compose -f compose.yaml -p "$project" down -v >/dev/null 2>&1) || true; docker rmi -f "$tag" >/dev/null 2>&1 || true; }
EXTRA_CLEANUP=(down "${EXTRA_CLEANUP[@]}")
now() { date +%s.%N; }
took() { python3 -c "print(f'{$(now) - $1:.0f} s')"; }

t=$(now)
"$SRC/scripts/debian-base.sh" || fail "no base image debian:bookworm-slim"
pass "base image debian:bookworm-slim ready ($(took "$t"))"
t=$(now)
docker build --network host -f "$SRC/docker/Dockerfile" -t "$tag" "$SRC" >"$WORK/build.log" 2>&1 \
  || fail "docker build: $(tail -n 20 "$WORK/build.log")"
pass "docker build -f docker/Dockerfile . ($(took "$t"), image $(docker image inspect -f '{{.Size}}' "$tag" | awk '{printf "%.0f MB", $1/1e6}'))"

"$BIN/skein" sim "$SRC/scenarios/square_turns.yaml" --out "$WORK/sim" -q --no-mcap
fly() {  # fly NAME [compose -f args...]: the committed compose file, outputs in $WORK/NAME
  local name=$1
  shift
  mkdir -p "$WORK/$name"
  local t0
  t0=$(now)
  set +e
  (cd "$SRC/docker" && SKEIN_OUT="$WORK/$name" timeout 300 docker-compose -f compose.yaml "$@" -p "$project" \
     up --abort-on-container-exit >"$WORK/$name.log" 2>&1)
  rc=$?
  set -e
  monitor_rc=$(docker inspect -f '{{.State.ExitCode}}' "${project}_monitor_1" 2>/dev/null || echo none)
  (cd "$SRC/docker" && docker-compose -f compose.yaml -p "$project" down -v >/dev/null 2>&1) || true
  flew=$(took "$t0")
}
fly plain
[ "$rc" = 0 ] && [ "$monitor_rc" = 0 ] || fail "plain compose flight: exit $rc, monitor $monitor_rc: $(tail -n 20 "$WORK/plain.log")"
cmp "$WORK/sim/timeseries.csv" "$WORK/plain/timeseries.csv" || fail "the compose flight's CSV differs from skein sim"
grep -q "condition: service_healthy" "$SRC/docker/compose.yaml" || fail "no healthcheck ordering in compose.yaml"
pass "docker/compose.yaml, lockstep: PASS, CSV identical to skein sim, exit status the monitor's ($flew)"

SKEIN_MODE=realtime SKEIN_SPEED=4 fly bad -f compose.bad-link.yaml
[ "$rc" = 0 ] && [ "$monitor_rc" = 0 ] || fail "bad-link compose flight: exit $rc, monitor $monitor_rc: $(tail -n 20 "$WORK/bad.log")"
grep -q "skein-netem: queue 0 on eth0: delay 200.0 ms" "$WORK/bad.log" || fail "skein-netem did not run in vehicle 2's container"
"$BIN/skein" run "$SRC/scenarios/square_turns.yaml" --mode realtime --speed 4 --domain "$(skein_domain 7)" \
  --out "$WORK/run" -q --no-mcap || fail "skein run of the same flight failed"
python3 - "$WORK" <<'PY' || fail "bad-link checks failed"
import csv, json, statistics, sys
w = sys.argv[1]
def lat(d, v):
    rows = csv.DictReader(open(f"{w}/{d}/timeseries.csv"))
    return statistics.median(float(r[f"v{v}_link_latency_s"]) for r in rows if r[f"v{v}_link_latency_s"])
bad = {v: lat("bad", v) for v in (1, 2, 3)}
# link_latency_s is in flight seconds: at x4, 200 ms of wall time is 0.8 s.
assert bad[2] >= 0.6, bad
assert bad[1] < 0.2 and bad[3] < 0.2, bad
s = {d: json.load(open(f"{w}/{d}/summary.json")) for d in ("bad", "run")}
crit = lambda d, n: next(c["value"] for c in s[d]["criteria"] if c["name"] == n)
for n in ("steady_rms_formation_error_m", "max_turn_formation_error_m", "min_separation_m"):
    print(f"  {n}: follower 2 at 200 ms (compose) {crit('bad', n):.4g}, unimpaired (skein run) {crit('run', n):.4g}")
print(f"  median reference-link margin, flight s: follower 1 {bad[1]:.3f}, follower 2 {bad[2]:.3f}, follower 3 {bad[3]:.3f}")
PY
pass "docker/compose.yaml + compose.bad-link.yaml, real time x4: PASS, follower 2 alone 200 ms late ($flew)"
