#!/usr/bin/env bash
# The client builds without server/: copies what the client needs (the top-level CMakeLists.txt,
# cmake/, proto/ and client/) into a tree that has no server/ and no shaders/, configures it with
# SLABCAST_CLIENT_ONLY and builds slabcast-view and slabcast-load there, warnings as errors, without
# optimisation (the compile is what is checked). An include of a server header, or a link to a
# server library, fails the build (ctest ClientBuildsAlone).
# Usage: tests/client/client-builds-alone.sh SOURCE_DIR WORK_DIR [COMPILER_LAUNCHER]
set -euo pipefail
src=$1
work=$2
launcher=${3:-}
rm -rf "$work"
mkdir -p "$work/tree"
cp -r "$src/CMakeLists.txt" "$src/cmake" "$src/proto" "$src/client" "$work/tree/"
for forbidden in server shaders; do
  if [ -e "$work/tree/$forbidden" ]; then
    echo "client-builds-alone: $forbidden/ was copied" >&2
    exit 1
  fi
done
args=(-S "$work/tree" -B "$work/build" -DCMAKE_BUILD_TYPE=None -DSLABCAST_WERROR=ON -DSLABCAST_CLIENT_ONLY=ON
      -DSLABCAST_BUILD_TESTS=OFF)
if [ -n "$launcher" ]; then
  args+=(-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_C_COMPILER_LAUNCHER="$launcher")
fi
cmake "${args[@]}" >"$work/configure.log" 2>&1 || { cat "$work/configure.log"; exit 1; }
if ! cmake --build "$work/build" -j 2 --target slabcast-view slabcast-load >"$work/build.log" 2>&1; then
  grep -E 'error|Error' "$work/build.log" | head -40
  exit 1
fi
# What the compile lines had on their include paths: proto/ and client/ only (and system folders).
if grep -o -- '-I[^ ]*' "$work/build/compile_commands.json" | grep -v -e "$work/tree/proto" -e "$work/tree/client" \
    -e "$work/build" | sort -u | grep .; then
  echo "client-builds-alone: the include paths above are neither proto/ nor client/" >&2
  exit 1
fi
echo "slabcast-view and slabcast-load built from proto/ and client/ alone ($work/tree)"
