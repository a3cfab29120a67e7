#!/usr/bin/env bash
# Installs skein's dependencies from Debian's archive: what building and flying it needs
# (`bootstrap.sh demo`, for ./demo.sh), and by default also what only the test suite uses
# (a headless browser, a container engine, faketime, Node.js for the independent readers).
# Idempotent: when everything is present it prints nothing and exits 0.
set -euo pipefail
want=${1:-test}
[ "$want" = demo ] || [ "$want" = test ] || { echo "bootstrap: usage: bootstrap.sh [demo|test]" >&2; exit 2; }

PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libcli11-dev libyaml-cpp-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev  # the build makes the tests and benchmarks too
  cyclonedds-dev cyclonedds-tools
  gnuplot-nox iproute2 procps python3 libnetfilter-queue-dev
  libcpp-httplib-dev                # the monitor's live view (--http)
  libssl-dev openssl                # DDS Security: credentials checked (libcrypto), made by skein keys
  libzstd-dev liblz4-dev            # flight.mcap's compressed chunks
)
if [ "$want" = test ]; then
  PACKAGES+=(
    nftables iptables               # skein-netem's rules in the network tests
    chromium                        # the live view's test loads the page headless
    docker.io docker-compose        # the docker-compose tests start their own engine
    debootstrap                     # the base image built here where no registry answers
    python3-yaml                    # scripts/compose.py checks the compose files it writes
    faketime                        # the clock-offset test moves one agent's wall clock
  )
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# The MCAP test's independent reader (@mcap/core, tests/tools/mcap) runs on Node.js: Debian's,
# unless the machine already has a node and an npm (then theirs, whatever packaged them).
if [ "$want" = test ] && { ! command -v node >/dev/null || ! command -v npm >/dev/null; }; then
  missing+=(nodejs npm)
fi
[ ${#missing[@]} -eq 0 ] && exit 0

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "bootstrap: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "bootstrap: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
