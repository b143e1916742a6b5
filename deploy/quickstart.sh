#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, and renders a stereo pair of the built-in
# phantom (a 45-plane MIP slab through the lungs) to PNG files, then says where they are.
# Usage: deploy/quickstart.sh [output-dir]   (root for the install step)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out}
build=$root/build

"$root/deploy/install-deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$(nproc)" --target slabcast-render
mkdir -p "$out"
"$build/server/app/slabcast-render" --volume phantom \
  --view '{"slab": {"thickness_mm": 37.5}, "stereo": {"parallax_deg": 1}}' \
  --left "$out/left.png" --right "$out/right.png" \
  --anaglyph "$out/anaglyph.png" --side-by-side "$out/side-by-side.png"
echo
echo "stereo pair written to:"
echo "  $out/left.png and $out/right.png (each eye, 512x512 grey)"
echo "  $out/anaglyph.png (red-cyan glasses) and $out/side-by-side.png (cross your eyes, or a 3-D TV)"
