#!/usr/bin/env bash
# The README's test command: installs what is missing, fetches the real DICOM test data, builds
# everything and runs every test but the gpu label. Usage: tests/run-all.sh [build-dir]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}

"$root/deploy/install-deps.sh"
"$root/tests/support/fetch-test-data.sh" "$root/tests/data"

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSLABCAST_WERROR=ON
cmake --build "$build" -j "$(nproc)"
cd "$build"
ctest --output-on-failure --label-exclude gpu -j "$(nproc)" --timeout 600
