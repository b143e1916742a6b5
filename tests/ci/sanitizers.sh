#!/usr/bin/env bash
# CI stage: the test suite under sanitizers, each in its own build folder (with ccache).
#   tests/ci/sanitizers.sh asan [build-dir]   ASan+UBSan build of everything; ctest all but gpu
#   tests/ci/sanitizers.sh tsan [build-dir]   TSan build of the threaded parts (the render service and
#                                             its volume residency, the stream server, the render
#                                             workers, slabcast-load) and their tests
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
    # -O1 -g1 (line tables: enough for symbolised stacks) halves the compile's CPU against
    # RelWithDebInfo's -O2 -g under ASan+UBSan (MessageCodec.cpp: 21 s against 41 s of CPU).
    flags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG")
    targets=(all)
    # 'static': checks that run no slabcast code (tests/README.md), nothing to instrument.
    tests=(--label-exclude 'gpu|static')
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    export LSAN_OPTIONS=suppressions=$root/tests/ci/lsan.supp:print_suppressions=0
    ;;
  tsan)
    build=${2:-$root/build-tsan}
    sanitize=thread
    # Line tables only, as the plain build in run-all.sh: 41 % less compile CPU than -g.
    flags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG")
    # Chosen by measurement (tests/run-all.sh's comment): the threaded code and the tests that
    # drive it through the real server process.
    targets=(slabcast-server slabcast-load slabcast-render StreamServerTest LoadToolTest SoakTest
      RenderServiceTest VolumeResidencyTest RenderWorkersTest RenderWorkerTest EncodedPairCacheTest ClientContextTest)
    tests=(-R '^(StreamServerTest|LoadToolTest|SoakTest|RenderServiceTest|VolumeResidencyTest|RenderWorkersTest|RenderWorkerTest|EncodedPairCacheTest|ClientContextTest)$')
    export TSAN_OPTIONS="suppressions=$root/tests/ci/tsan.supp:halt_on_error=1:second_deadlock_stack=1:report_signal_unsafe=0"
    ;;
  *)
    echo "sanitizers.sh: unknown kind $kind (asan or tsan)" >&2
    exit 2
    ;;
esac

mkdir -p "$build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSLABCAST_WERROR=ON -DSLABCAST_SANITIZE=$sanitize \
  "${flags[@]}" "${launcher[@]}" > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
start=$SECONDS
for t in "${targets[@]}"; do
  cmake --build "$build" -j "$(nproc)" --target "$t"
done
built=$SECONDS
# The CPU the build took (all children, user and system): what it costs on an idle machine.
times > "$build/build-times.txt"
build_cpu=$(tail -1 "$build/build-times.txt")
# SLABCAST_STAGE_BUILD_ONLY=1: configure and build, run nothing (run-all.sh builds the stages ahead,
# behind the plain suite's tests).
if [ "${SLABCAST_STAGE_BUILD_ONLY:-0}" = 1 ]; then
  echo "sanitizers.sh $kind: built in $((built - start)) s (CPU user/system: $build_cpu)"
  exit 0
fi
cd "$build"
status=0
ctest --output-on-failure "${tests[@]}" -j "$(nproc)" --timeout 900 || status=$?
echo "sanitizers.sh $kind: build $((built - start)) s (CPU user/system: $build_cpu), ctest $((SECONDS - built)) s"
exit $status
