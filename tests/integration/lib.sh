# Shared by the integration tests: paths, a scratch folder, cleanup of what a test started,
# and small assertions. Every test uses its own DDS domain and the shipped loopback config.
set -euo pipefail
BIN=${1:?usage: $0 BUILD_BIN_DIR}
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
export CYCLONEDDS_URI="file://$SRC/dds/cyclonedds-loopback.xml"
WORK=$(mktemp -d /tmp/skein-it.XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]:-}"; do [ -n "$p" ] && kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.2
  for p in "${PIDS[@]:-}"; do [ -n "$p" ] && kill -KILL "$p" 2>/dev/null || true; done
  [ -n "${KEEP_WORK:-}" ] || rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }
# Processes whose command line mentions this test's domain (what must not survive).
survivors() { pgrep -f -- "--domain $1( |\$)" || true; }
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
