#!/usr/bin/env bash
# The shipped scenarios' flights, fingerprinted: `skein sim` of every scenario under
# scenarios/, and the SHA-256 of its timeseries.csv and of its summary.json. A change that is
# meant to leave behaviour alone (a restructuring, a refactoring) must leave every fingerprint
# as it was. The summary's "run" block (command line, host, pid, start time, version) says how the run was made, not what
# flew, and is left out.
#
#   scripts/golden.sh [BUILD_BIN_DIR]            compare with tests/golden/sim.sha256 (exit 1 if any differs)
#   scripts/golden.sh --update [BUILD_BIN_DIR]   write tests/golden/sim.sha256 afresh
#
# The fingerprints hold for this compiler and these flags (x86-64, Release): another
# toolchain may round differently, and is then updated once, on purpose.
set -euo pipefail
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
update=0
if [ "${1:-}" = --update ]; then update=1; shift; fi
BIN=${1:-$SRC/build/bin}
GOLDEN=$SRC/tests/golden/sim.sha256
WORK=$(mktemp -d /tmp/skein-golden.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
out=$WORK/sim.sha256
cd "$SRC"
n=0
for f in $(find scenarios -name '*.yaml' | LC_ALL=C sort); do
  d=$WORK/run
  rc=0
  "$BIN/skein" sim -q --no-mcap --force --out "$d" "$f" >"$WORK/log" 2>&1 || rc=$?
  # 0: passed, 1: a criterion failed (the unprotected avoidance cases are meant to).
  if [ $rc -gt 1 ]; then cat "$WORK/log" >&2; echo "golden: $f: skein sim exited $rc" >&2; exit 3; fi
  ts=$(sha256sum <"$d/timeseries.csv" | cut -d' ' -f1)
  sm=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d.pop("run"); print(json.dumps(d, sort_keys=True))' \
       "$d/summary.json" | sha256sum | cut -d' ' -f1)
  echo "$f timeseries.csv $ts" >>"$out"
  echo "$f summary.json $sm" >>"$out"
  n=$((n + 1))
done
if [ $update = 1 ]; then
  cp "$out" "$GOLDEN"
  echo "golden: wrote $GOLDEN ($n scenarios)"
  exit 0
fi
if diff -u "$GOLDEN" "$out" >"$WORK/diff"; then
  echo "golden: $n scenarios, every timeseries.csv and summary.json as recorded"
  exit 0
fi
cat "$WORK/diff"
echo "golden: the flights differ from tests/golden/sim.sha256 (lines above; + is now)." >&2
echo "golden: if the change is meant to alter behaviour, run scripts/golden.sh --update and say why in the commit." >&2
exit 1
