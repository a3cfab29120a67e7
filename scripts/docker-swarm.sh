#!/usr/bin/env bash
# Flies a scenario under docker-compose: one container per vehicle plus a monitor, on a
# compose network of their own (internal: no route out), each container with a Cyclone
# configuration bound to its eth0 and unicast peers at the other containers' addresses.
#
# usage: scripts/docker-swarm.sh SCENARIO [--mode lockstep|realtime] [--speed X]
#                                [--out DIR] [--build DIR] [--project NAME] [--subnet A.B.C]
#                                [--secure KEYS] [--print-compose]
#   --project NAME    compose project name (default skein<pid>): its containers and network
#   --subnet A.B.C    the compose network's /24 (default 10.78.0); two swarms at once need two
#   --secure KEYS     fly with DDS Security: the key folder of `skein keys` for this scenario;
#                     each container gets the CA certificates, the governance and only its
#                     own identity folder (never another's key, never ca-private/)
#   --print-compose   write the compose file to stdout and run nothing
# Needs a running Docker engine and docker-compose (Debian: docker.io, docker-compose).
# The offline path: the image is built FROM scratch out of this build's binaries and their
# libraries (docker/Dockerfile.scratch), needing neither a registry nor a package archive;
# docker/Dockerfile builds from source. The compose file is scripts/compose.py --offline.
set -euo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
scenario="" mode=lockstep speed=1 out="" build="$SRC/build" print=0 project=skein$$ subnet=10.78.0 keys=""
while [ $# -gt 0 ]; do
  case "$1" in
    --mode) mode=$2; shift 2 ;;
    --speed) speed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --project) project=$2; shift 2 ;;
    --subnet) subnet=$2; shift 2 ;;
    --secure) keys=$(cd "$2" && pwd); shift 2 ;;
    --print-compose) print=1; shift ;;
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "docker-swarm.sh: unknown option '$1'" >&2; exit 2 ;;
    *) scenario=$1; shift ;;
  esac
done
[ -f "$scenario" ] || { echo "docker-swarm.sh: no scenario file '$scenario'" >&2; exit 2; }
"$build/bin/skein" validate "$scenario" >/dev/null || exit 2
name=$(sed -n 's/^name: *//p' "$scenario" | head -1)
out=${out:-$SRC/runs/docker-$name}
if [ -n "$keys" ]; then
  "$build/bin/skein" keys "$keys" --scenario "$scenario" --check > /dev/null || exit 2
fi

# The compose file and its Cyclone configuration (scripts/compose.py --offline), in $out.
compose() { python3 "$SRC/scripts/compose.py" "$scenario" --dir "$out" --subnet "$subnet" --image skein:local --offline ${keys:+--secure "$keys"}; }

if [ $print = 1 ]; then compose; exit 0; fi
command -v docker >/dev/null && docker info >/dev/null 2>&1 || { echo "docker-swarm.sh: no Docker engine running" >&2; exit 3; }
command -v docker-compose >/dev/null || { echo "docker-swarm.sh: docker-compose not installed" >&2; exit 3; }

# Stage the image's root: binaries, their libraries (with the loader), the scenarios.
stage=$(mktemp -d /tmp/skein-docker.XXXXXX)
trap 'rm -rf "$stage"' EXIT
root="$stage/rootfs"
mkdir -p "$root/skein/bin" "$root/tmp" "$root/out" "$root/run"
cp "$build/bin/skein" "$build/bin/skein-agent" "$build/bin/skein-monitor" "$root/skein/bin/"
# Cyclone's DDS Security plugins are loaded at run time (not in ldd): they and what they link.
plugins=$(ls /usr/lib/x86_64-linux-gnu/libddsc0debian/libdds_security_*.so 2>/dev/null || true)
for lib in $plugins $(ldd "$build"/bin/skein* $plugins | awk '/=> \//{print $3} /^[ \t]*\/lib/{print $1}' | sort -u); do
  mkdir -p "$root$(dirname "$lib")"
  cp -L "$lib" "$root$lib"
done
cp -r "$SRC/scenarios" "$root/skein/"
cp "$SRC/docker/Dockerfile.scratch" "$stage/Dockerfile"
docker build -q -t skein:local "$stage" > "$stage/build.log" 2>&1 || { cat "$stage/build.log" >&2; exit 3; }

mkdir -p "$out/out"
compose > "$out/docker-compose.yml"
python3 "$SRC/scripts/compose.py" "$scenario" --subnet "$subnet" --config > "$out/cyclonedds-compose.xml"
cd "$out"
set +e
SKEIN_MODE=$mode SKEIN_SPEED=$speed SKEIN_OUT=./out SKEIN_IMAGE=skein:local SKEIN_SUBNET=$subnet docker-compose -p "$project" up --abort-on-container-exit \
  --exit-code-from monitor > compose.log 2>&1
rc=$?
set -e
docker-compose -p "$project" down -v >/dev/null 2>&1 || true
cat out/summary.txt 2>/dev/null || tail -n 20 compose.log
echo "outputs: $out/out (timeseries.csv, link.csv, summary.json); compose log: $out/compose.log"
exit $rc
