#!/usr/bin/env bash
# The README's test command: installs what is missing, fetches the real DICOM test data, builds
# everything and runs every test but the gpu label; then the hardening stages (tests/ci/): the fuzz
# targets, the ASan+UBSan suite and the TSan suite, each in its own build folder next to the build.
# Usage: tests/run-all.sh [build-dir]
#   SLABCAST_CI_STAGES="fuzz tsan" (default; "fuzz asan tsan" adds the ASan+UBSan suite, not yet on by
#   default, see tests/ci/README.md; "" for the plain suite only), FUZZ_SECONDS=30.
# Stage times are printed at the end. Measured on the 2-core development machine while other
# engineers built on it (load 8 to 12, so upper bounds; tests/ci/README.md has the table):
#   plain ctest -j2: 6.4 min (DicomReaderProcessTest's 1,600 child processes: 5.4 min of it, in
#     parallel with the rest; SoakTest 1 min);
#   fuzz: 4.2 min with its build up to date (7 targets x 30 s);
#   tsan: build about 7 CPU-minutes (estimated: 4 min on an idle machine; 48 min of wall at load 10),
#     ctest 4.4 min at load 10: about 9 minutes on a clean clone;
#   asan (-O1 -g1): the server and StreamServerTest's half of the build took 12.3 CPU-minutes, so the
#     whole build about 25 (13 min idle); its ctest is untimed. With it CI would be about 45 minutes:
#     time it once on a quiet machine before adding it, and leave out its e2e label first if needed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
stages=${SLABCAST_CI_STAGES-fuzz tsan}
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
