# Shared by the integration tests: paths, this run's slot of the machine (DDS domains and
# namespace names, scripts/slot.sh), a scratch folder, cleanup of what the test started and
# small assertions. Every test runs in a process group of its own (it re-executes itself
# under setsid) and at the end kills that group only: nothing another run started is touched.
set -euo pipefail
if [ -z "${SKEIN_IT_GROUP:-}" ]; then
  export SKEIN_IT_GROUP=1
  exec setsid --wait bash "$0" "$@"
fi
BIN=${1:?usage: $0 BUILD_BIN_DIR}
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
source "$SRC/scripts/slot.sh"
export CYCLONEDDS_URI="file://$SRC/dds/cyclonedds-loopback.xml"
WORK=$(mktemp -d /tmp/skein-it.XXXXXX)
# What a program writes to a default relative path (an agent's runs/<scenario>/blackbox)
# lands in this scratch folder, never in the checkout ctest runs the tests from.
cd "$WORK"
PIDS=()
EXTRA_CLEANUP=()   # commands a test adds (namespaces, engines), run before the group is killed
cleanup() {
  local c
  for c in "${EXTRA_CLEANUP[@]:-}"; do [ -n "$c" ] && eval "$c" || true; done
  for p in "${PIDS[@]:-}"; do [ -n "$p" ] && kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.2
  # Everything left in this test's process group (not the test itself).
  for p in $(pgrep -g $$ 2>/dev/null || true); do [ "$p" != $$ ] && kill -KILL "$p" 2>/dev/null || true; done
  [ -n "${KEEP_WORK:-}" ] || rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }
# Processes of this test's group whose command line names a DDS domain (what must not survive).
survivors() { pgrep -g $$ -f -- "--domain $1( |\$)" || true; }
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
# new_netns NAME...: network namespaces for this test, each with its loopback up (a crashed
# run's of the same names removed first); at the end everything in them is killed and they
# are removed. Skips the test (exit 77) when not root or when namespaces cannot be made.
NETNS=()
netns_cleanup() {
  local ns p
  for ns in "${NETNS[@]:-}"; do
    [ -n "$ns" ] || continue
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
}
new_netns() {
  [ "$(id -u)" = 0 ] || { echo "SKIP: needs root for ip netns"; exit 77; }
  local ns
  for ns in "$@"; do
    ip netns del "$ns" 2>/dev/null || true
    ip netns add "$ns" 2>/dev/null || { echo "SKIP: cannot create network namespaces"; exit 77; }
    [ ${#NETNS[@]} -gt 0 ] || EXTRA_CLEANUP+=(netns_cleanup)
    NETNS+=("$ns")
    ip -n "$ns" link set lo up
  done
}
# wait_for PID SECONDS: waits for a child with a bound; its exit status, or fails on time-out.
wait_for() {
  local pid=$1 limit=$2 t=0
  while kill -0 "$pid" 2>/dev/null; do
    [ $t -lt $((limit * 50)) ] || fail "process $pid still running after ${limit} s"
    sleep 0.02
    t=$((t + 1))
  done
  local rc=0
  wait "$pid" || rc=$?
  return $rc
}

# docker_engine: a Docker engine for this test (and docker-compose): the running one, or one
# started here (dockerd --iptables=false --bridge=none) and stopped at the end. One engine
# serves every suite on the machine: the test holds a machine-wide lock while it uses it,
# waiting at most 10 minutes for another suite's turn. Skips the test (exit 77), saying why,
# where no engine can run.
docker_engine() {
  command -v dockerd >/dev/null && command -v docker-compose >/dev/null \
    || { echo "SKIP: docker.io / docker-compose not installed"; exit 77; }
  exec {engine_lock}> /tmp/skein-docker-engine.lock
  flock -w 600 $engine_lock || fail "another suite held the Docker engine for 10 minutes"
  DOCKERD=""
  if ! docker info >/dev/null 2>&1; then
    [ "$(id -u)" = 0 ] || { echo "SKIP: no Docker engine running and not root to start one"; exit 77; }
    dockerd --iptables=false --bridge=none > "$WORK/dockerd.log" 2>&1 &
    DOCKERD=$!
    for _ in $(seq 100); do docker info >/dev/null 2>&1 && break; sleep 0.2; done
    docker info >/dev/null 2>&1 || { echo "SKIP: the Docker engine does not start here: $(tail -n 2 "$WORK/dockerd.log")"; kill $DOCKERD; exit 77; }
  fi
  EXTRA_CLEANUP+=(stop_engine)
}
stop_engine() { [ -n "${DOCKERD:-}" ] && { kill "$DOCKERD"; wait_for "$DOCKERD" 30 || true; }; }
