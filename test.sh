#!/usr/bin/env bash
# Builds skein and runs every test. Installs what it needs (Debian packages) first.
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/bootstrap.sh
BUILD=${SKEIN_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
# This run's share of the machine (DDS domains, namespaces): README, "Running the tests".
source scripts/slot.sh
echo "test.sh: slot $SKEIN_SLOT (DDS domains $(skein_domain 0)-$(skein_domain 19))"
cd "$BUILD"
ctest --output-on-failure --timeout 600 "$@"
