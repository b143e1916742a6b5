#!/usr/bin/env bash
# The README's test command: installs what is missing, fetches the real DICOM test data, builds
# everything and runs every test but the gpu label; then the hardening stages (tests/ci/): the
# ASan+UBSan suite, the TSan suite and the fuzz targets, each in its own build folder next to the
# build.
# Usage: tests/run-all.sh [build-dir]
#   SLABCAST_CI_STAGES="asan tsan fuzz" (the default; any subset, "" for the plain suite only),
#   FUZZ_SECONDS=30, SLABCAST_CI_PREBUILD=0 to build each stage only in its turn.
# The stages' builds run ahead, behind the tests: see prebuild below. Stage times are printed at
# the end; tests/ci/README.md has the measurements behind the choice of stages and their order.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
stages=${SLABCAST_CI_STAGES-asan tsan fuzz}
timings=()
started=$SECONDS

timed() {
  local name=$1
  shift
  local start=$SECONDS
  "$@"
  timings+=("$(printf '%-8s %5d s' "$name" $((SECONDS - start)))")
}

# -g1 (line tables: file and line in every backtrace and sanitizer report, no variable locations)
# instead of RelWithDebInfo's -g: it takes 41 % less compile CPU (server/net/StreamServer.cpp: 7.8
# against 13.2 s), and the test build needs no more.
plain_build() {
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSLABCAST_WERROR=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
  cmake --build "$build" -j "$(nproc)"
}

plain_test() {
  (cd "$build" && ctest --output-on-failure --label-exclude gpu -j "$(nproc)" --timeout 600)
}

# One hardening stage: its build (SLABCAST_STAGE_BUILD_ONLY=1) or its build and run.
run_stage() {
  case "$1" in
    fuzz) "$root/tests/ci/fuzz.sh" "$build-fuzz" ;;
    asan | tsan) "$root/tests/ci/sanitizers.sh" "$1" "$build-$1" ;;
  esac
}

# Builds every stage, in stage order, at the lowest CPU priority, while the tests run. A ctest run
# here spends much of its time waiting (on servers, child processes, timers, the soak's minute), and
# a nice 19 build takes only the CPU the tests leave: against a nice 0 task the kernel gives it about
# 1.5 % of a core. Each stage then waits for its build to be done and runs; its own build step finds
# nothing left to do. A failed build is rebuilt in the stage's turn, where its errors are shown.
prebuild() {
  local stage
  for stage in $stages; do
    SLABCAST_STAGE_BUILD_ONLY=1 run_stage "$stage" > "$build/prebuild-$stage.log" 2>&1 || true
    touch "$build/prebuild-$stage.done"
  done
}

wait_for_prebuild() {
  local marker="$build/prebuild-$1.done"
  while [ -n "$prebuilder" ] && [ ! -e "$marker" ] && kill -0 "$prebuilder" 2> /dev/null; do
    sleep 2
  done
}

# The prebuild runs in its own session (setsid), so that a failure here stops all of it.
stop_prebuild() {
  if [ -n "$prebuilder" ]; then
    kill -- -"$prebuilder" 2> /dev/null || true
  fi
}

"$root/deploy/install-deps.sh"
"$root/tests/support/fetch-test-data.sh" "$root/tests/data"

for stage in $stages; do
  case "$stage" in
    asan | tsan | fuzz) rm -f "$build/prebuild-$stage.done" ;;
    *) echo "run-all: unknown stage $stage (asan, tsan, fuzz)" >&2; exit 2 ;;
  esac
done
timed build plain_build
prebuilder=
trap stop_prebuild EXIT
if [ -n "$stages" ] && [ "${SLABCAST_CI_PREBUILD:-1}" = 1 ]; then
  export root build stages
  export -f prebuild run_stage
  setsid nice -n 19 bash -c prebuild &
  prebuilder=$!
fi
timed ctest plain_test
for stage in $stages; do
  wait_for_prebuild "$stage"
  timed "$stage" run_stage "$stage"
done
if [ -n "$prebuilder" ]; then
  wait "$prebuilder" || true
  prebuilder=
fi
echo "run-all: stage times (a stage's time excludes what its build took ahead, behind the tests)"
printf '  %s\n' "${timings[@]}"
printf '  %-8s %5d s\n' total $((SECONDS - started))
