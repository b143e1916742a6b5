#!/usr/bin/env bash
# CI stage: the test suite under sanitizers, each in its own build folder (with ccache).
#   tests/ci/sanitizers.sh asan [build-dir]   ASan+UBSan build of everything; ctest all but gpu
#   tests/ci/sanitizers.sh tsan [build-dir]   TSan build of the threaded parts (the render service,
#                                             the stream server, slabcast-load) and their tests
# Suppressions (library code only, each with its reason) are in tests/ci/lsan.supp and tsan.supp.
# The DICOM header-corruption sweeps run 300 cases here, not 1,500 (each is a fresh child process,
# several times slower under ASan); the plain ctest runs them all.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
kind=${1:?usage: sanitizers.sh asan|tsan [build-dir]}
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
export SLABCAST_CORRUPTION_CASES=300

case "$kind" in
  asan)
    build=${2:-$root/build-asan}
    sanitize=address,undefined
    targets=(all)
    tests=(--label-exclude gpu)
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    export LSAN_OPTIONS=suppressions=$root/tests/ci/lsan.supp:print_suppressions=0
    ;;
  tsan)
    build=${2:-$root/build-tsan}
    sanitize=thread
    # Chosen by measurement (tests/run-all.sh's comment): the threaded code and the tests that
    # drive it through the real server process.
    targets=(slabcast-server slabcast-load slabcast-render StreamServerTest LoadToolTest SoakTest)
    tests=(-R '^(StreamServerTest|LoadToolTest|SoakTest)$')
    export TSAN_OPTIONS="suppressions=$root/tests/ci/tsan.supp:halt_on_error=1:second_deadlock_stack=1:report_signal_unsafe=0"
    ;;
  *)
    echo "sanitizers.sh: unknown kind $kind (asan or tsan)" >&2
    exit 2
    ;;
esac

mkdir -p "$build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSLABCAST_WERROR=ON -DSLABCAST_SANITIZE=$sanitize \
  "${launcher[@]}" > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
for t in "${targets[@]}"; do
  cmake --build "$build" -j "$(nproc)" --target "$t"
done
cd "$build"
ctest --output-on-failure "${tests[@]}" -j "$(nproc)" --timeout 900
