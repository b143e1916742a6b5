#!/usr/bin/env bash
# The gain of the GL cast's screen rectangle (server/render/gl/SlabScreenRect.hpp): slabcast-render
# --bench (full casts, caches off, median pairs/s) of a 512x512 stereo MIP at the lung window, with the
# skip on and off (SLABCAST_GL_SCREEN_RECT=0), at zoom 1 and zoomed out, straight and rotated (x 20,
# y 15 degrees), N = 9 and 45. The two variants alternate within each cell, ROUNDS times, and the
# table gives the median of the rounds, so that the machine's drift falls on both alike.
# Usage: tests/bench/gl-screen-rect.sh BUILD_DIR [VOLUME] [SECONDS_PER_RUN] [ROUNDS]
#   e.g. tests/bench/gl-screen-rect.sh build phantom 1 3   (ZOOMS="1 0.5" for fewer cells)
set -euo pipefail
build=${1:?usage: gl-screen-rect.sh BUILD_DIR [VOLUME] [SECONDS] [ROUNDS]}
volume=${2:-phantom}
seconds=${3:-1}
rounds=${4:-3}
render=$build/server/app-render/slabcast-render

spacing=$("$render" --volume "$volume" --view '{}' --bench --bench-pairs 1 --bench-seconds 0.01 --quiet 2>/dev/null |
  tail -1 | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["volume"]["spacing_mm"][2])')

bench() {  # on|off view -> pairs/s
  local rect=1
  [ "$1" = off ] && rect=0
  SLABCAST_GL_SCREEN_RECT=$rect "$render" --backend gl --volume "$volume" --view "$2" --bench \
    --bench-seconds "$seconds" --quiet 2>/dev/null |
    tail -1 | python3 -c 'import json,sys; print("%.2f" % json.load(sys.stdin)["pairs_per_s"])'
}
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }

echo "# $volume, slice spacing $spacing mm; 512x512 stereo MIP, lung window, gl backend"
echo "# $("$render" --backend gl --volume "$volume" --view '{}' --bench --bench-pairs 1 --bench-seconds 0.01 --quiet 2>/dev/null |
  tail -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["renderer"])')"
echo "# median of $rounds rounds of $seconds s per cell, skip off and on alternating"
echo "| zoom | view | N | every pixel (pairs/s) | screen rectangle (pairs/s) | gain |"
echo "|---|---|---|---|---|---|"
for zoom in ${ZOOMS:-1 0.7 0.5 0.25}; do
  for rot in straight rotated; do
    r='{"x_deg": 0, "y_deg": 0}'
    [ "$rot" = rotated ] && r='{"x_deg": 20, "y_deg": 15}'
    for n in 9 45; do
      t=$(python3 -c "print($n * $spacing / 3)")
      view="{\"slab\": {\"thickness_mm\": $t, \"samples_per_slice\": 3}, \"rotation\": $r, \"zoom\": $zoom}"
      offs=() ons=()
      for ((i = 0; i < rounds; ++i)); do
        offs+=("$(bench off "$view")")
        ons+=("$(bench on "$view")")
      done
      off=$(median "${offs[@]}")
      on=$(median "${ons[@]}")
      echo "| $zoom | $rot | $n | $off | $on | $(python3 -c "print('%.2fx' % ($on / $off))") |"
    done
  done
done
