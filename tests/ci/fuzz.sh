#!/usr/bin/env bash
# CI stage: builds the libFuzzer targets (tests/fuzz, clang-14 with ASan+UBSan) in their own folder
# and runs each for a bounded time on a copy of its committed seed corpus. Prints one line per
# target with its executions; fails if any target finds a crash, a leak or a timeout (the input is
# left in the work folder and named in the output: commit it to the corpus with a unit test).
# Usage: tests/ci/fuzz.sh [build-dir] [seconds-per-target]   (defaults: build-fuzz, $FUZZ_SECONDS or 30)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(realpath -m "${1:-$root/build-fuzz}")
seconds=${2:-${FUZZ_SECONDS:-30}}
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)

mkdir -p "$build"
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSLABCAST_FUZZ=ON \
  -DSLABCAST_BUILD_TESTS=OFF "${launcher[@]}" > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target slabcast_fuzzers
# SLABCAST_STAGE_BUILD_ONLY=1: build only (run-all.sh builds the stages ahead of their turn).
[ "${SLABCAST_STAGE_BUILD_ONLY:-0}" = 1 ] && exit 0

work=$(mktemp -d /tmp/slabcast-fuzz.XXXXXX)
# Leaks inside libraries (teem), each with its reason, are in lsan.supp; ours fail the target.
export LSAN_OPTIONS=suppressions=$root/tests/ci/lsan.supp:print_suppressions=0
# One target a core at a time (each still runs its full time): on 2 cores the stage's fuzzing
# takes half the wall of running them one after another.
run_target() {
  local target=$1 corpus=$2
  mkdir -p "$work/$target/corpus" "$work/$target/artifacts"
  cp "$corpus"* "$work/$target/corpus/"
  local log="$work/$target/log" result
  # teem is built without frame pointers: only the slow unwinder sees the whole stack of a leak
  # inside it, which lsan.supp's library-only entries need to match.
  local unwind=1
  [ "$target" = fuzz_nrrd ] && unwind=0
  # -rss_limit_mb: the loaders allocate what a header claims up to their own limits; 2 GB is over
  # every limit that is not a bug. -timeout: one input for more than 10 s is a hang.
  if (cd "$work/$target" && ASAN_OPTIONS=fast_unwind_on_malloc=$unwind "$build/tests/fuzz/$target" -max_total_time="$seconds" -print_final_stats=1 \
        -rss_limit_mb=2560 -timeout=10 -artifact_prefix="$work/$target/artifacts/" corpus > "$log" 2>&1); then
    result=ok
  else
    result="FAILED: $(ls "$work/$target/artifacts" | head -1) ($(grep -m1 -E 'ERROR|SUMMARY' "$log" || true))"
  fi
  local runs rate
  runs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}' || true)
  rate=$(awk -v r="${runs:-0}" -v s="$seconds" 'BEGIN { printf "%.0f", r / s }')
  printf '%-22s %10s %8s %8s  %s\n' "$target" "${runs:-?}" "$rate" "$(ls "$work/$target/corpus" | wc -l)" "$result" \
    > "$work/$target/line"
}

targets=()
for corpus in "$root"/tests/fuzz/corpus/*/; do
  target=$(basename "$corpus")
  targets+=("$target")
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do
    wait -n || true
  done
  run_target "$target" "$corpus" &
done
wait
failed=0
printf '%-22s %10s %8s %8s  %s\n' target executions "exec/s" corpus result
for target in "${targets[@]}"; do
  cat "$work/$target/line"
  grep -q '  ok$' "$work/$target/line" || failed=1
done
if [ "$failed" -ne 0 ]; then
  echo "fuzz: a target failed; its log and input are under $work" >&2
  exit 1
fi
rm -rf "$work"
