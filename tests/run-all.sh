#!/usr/bin/env bash
# The README's test command: installs what is missing, fetches the real DICOM test data, builds
# everything and runs every test but the gpu label; then the hardening stages (tests/ci/): the fuzz
# targets, the ASan+UBSan suite and the TSan suite, each in its own build folder next to the build.
# Usage: tests/run-all.sh [build-dir]
#   SLABCAST_CI_STAGES="fuzz" (default; add asan and tsan once their findings are fixed, see
#   tests/ci/README.md; "" for the plain suite only), FUZZ_SECONDS=30.
# Stage times are printed at the end. Measured on the 2-core development machine while other
# engineers built on it (load 8 to 11, so upper bounds):
#   plain ctest -j2: 6.4 min (DicomReaderProcessTest's 1,600 child processes: 5.4 min of it, in
#     parallel with the rest; SoakTest 1 min);
#   fuzz: 4.2 min with its build up to date (7 targets x 30 s);
#   asan, volume and codec tests only: 3.8 min of ctest -j2.
# The full ASan and the TSan builds could not be timed there (each is a build of the whole server
# under a sanitizer, without ccache hits on a clean clone); time them on an idle machine, and if CI
# passes 45 minutes, drop asan's e2e label first (tests/ci/README.md).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
stages=${SLABCAST_CI_STAGES-fuzz}
timings=()

timed() {
  local name=$1
  shift
  local start=$SECONDS
  "$@"
  timings+=("$(printf '%-8s %5d s' "$name" $((SECONDS - start)))")
}

plain() {
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSLABCAST_WERROR=ON
  cmake --build "$build" -j "$(nproc)"
  (cd "$build" && ctest --output-on-failure --label-exclude gpu -j "$(nproc)" --timeout 600)
}

"$root/deploy/install-deps.sh"
"$root/tests/support/fetch-test-data.sh" "$root/tests/data"

timed plain plain
for stage in $stages; do
  case "$stage" in
    fuzz) timed fuzz "$root/tests/ci/fuzz.sh" "$build-fuzz" ;;
    asan) timed asan "$root/tests/ci/sanitizers.sh" asan "$build-asan" ;;
    tsan) timed tsan "$root/tests/ci/sanitizers.sh" tsan "$build-tsan" ;;
    *) echo "run-all: unknown stage $stage (fuzz, asan, tsan)" >&2; exit 2 ;;
  esac
done
echo "run-all: stage times"
printf '  %s\n' "${timings[@]}"
