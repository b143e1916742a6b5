#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, renders one stereo pair of the built-in
# chest phantom to PNG files (so there is something to look at even without a browser), then starts
# slabcast-server on the phantom and says how to watch it. Ctrl-C stops the server.
# Usage: deploy/quickstart.sh [--port N] [--out DIR]   (root for the install step)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
port=8765
out=$root/out
while [ $# -gt 0 ]; do
  case $1 in
    --port) port=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "usage: deploy/quickstart.sh [--port N] [--out DIR]" >&2; exit 2 ;;
  esac
done
build=$root/build

"$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$(nproc)" --target slabcast-render slabcast-server slabcast-view slabcast-web

mkdir -p "$out"
"$build/server/app-render/slabcast-render" --quiet --volume phantom \
  --view '{"slab": {"thickness_mm": 37.5}}' \
  --left "$out/left.png" --right "$out/right.png" --anaglyph "$out/anaglyph.png" --side-by-side "$out/side-by-side.png"

cat <<MSG

A stereo pair of the phantom (45-plane MIP slab) is in $out/: left.png, right.png,
anaglyph.png (red-cyan glasses), side-by-side.png.

Starting slabcast-server on the phantom at 127.0.0.1:$port. Watch it with any of:
  browser:        http://127.0.0.1:$port/   (drag: window/level, wheel: slab, shift+wheel: thickness)
  native viewer:  $build/client/native/slabcast-view ws://127.0.0.1:$port --stereo anaglyph
  snapshots:      $build/client/native/slabcast-view ws://127.0.0.1:$port --snapshot $out/stream --count 3
  metrics:        curl -s http://127.0.0.1:$port/metrics
Ctrl-C stops it.

MSG
exec "$build/server/app-server/slabcast-server" --volume phantom --port "$port"
