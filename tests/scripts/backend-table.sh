#!/usr/bin/env bash
# The render README's backend table: slabcast-render --bench (caches off, median pairs/s) of a 512x512
# stereo MIP at the lung window, planes 0.5 mm apart (3 a slice), N = 1, 9, 15 and 45, straight and
# rotated (x 20, y 15 degrees), for each backend, then --bench-window (window/level only, the cached
# projection) per backend. Backends alternate within each cell, so that the machine's drift between
# runs (10-20 % here) falls on both alike. VTK's column is the issue's measurement of VTK 9.1's GPU
# ray-cast mapper on this machine's Mesa (issue 8), not re-measured here.
# Usage: tests/bench/backend-table.sh BUILD_DIR [VOLUME] [SECONDS_PER_CELL] [BACKENDS]
#   e.g. tests/bench/backend-table.sh build /tmp/head.nrrd 2 "cpu gl"
set -euo pipefail
build=${1:?usage: backend-table.sh BUILD_DIR [VOLUME] [SECONDS] [BACKENDS]}
volume=${2:-phantom}
seconds=${3:-2}
read -r -a backends <<<"${4:-cpu gl}"
render=$build/server/app-render/slabcast-render

# Slice spacing of the volume, for N = thickness * 3 / spacing.
spacing=$("$render" --volume "$volume" --view '{}' --bench --bench-pairs 1 --bench-seconds 0.01 --quiet 2>/dev/null |
  tail -1 | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["volume"]["spacing_mm"][2])')
if [ "$spacing" = 0 ]; then
  echo "backend-table: cannot read the slice spacing of $volume" >&2
  exit 1
fi

bench() {  # backend view -> pairs/s
  "$render" --backend "$1" --volume "$volume" --view "$2" "${@:3}" --bench-seconds "$seconds" --quiet 2>/dev/null |
    tail -1 | python3 -c 'import json,sys; print("%.1f" % json.load(sys.stdin)["pairs_per_s"])'
}
name() {
  "$render" --backend "$1" --volume "$volume" --view '{}' --bench --bench-pairs 1 --bench-seconds 0.01 --quiet 2>/dev/null |
    tail -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["renderer"])'
}

echo "# $volume, slice spacing $spacing mm; 512x512 stereo MIP, lung window, $seconds s a cell"
for b in "${backends[@]}"; do
  echo "# $b: $(name "$b")"
done
header="| N |"
rule="|---|"
for b in "${backends[@]}"; do
  header+=" $b straight | $b rotated |"
  rule+="---|---|"
done
header+=" VTK gpu straight (issue) |"
rule+="---|"
[ "${#backends[@]}" -ge 2 ] && header+=" ${backends[0]}/${backends[1]} straight | ${backends[0]}/${backends[1]} rotated |" && rule+="---|---|"
echo "$header"
echo "$rule"
declare -A vtk=([1]=17.8 [9]=16.0 [15]=- [45]=8.3)
for n in 1 9 15 45; do
  t=$(python3 -c "print($n * $spacing / 3)")
  declare -A rate=()
  for rot in straight rotated; do
    r='{"x_deg": 0, "y_deg": 0}'
    [ "$rot" = rotated ] && r='{"x_deg": 20, "y_deg": 15}'
    view="{\"slab\": {\"thickness_mm\": $t, \"samples_per_slice\": 3}, \"rotation\": $r}"
    for b in "${backends[@]}"; do
      rate[$b-$rot]=$(bench "$b" "$view" --bench)
    done
  done
  row="| $n |"
  for b in "${backends[@]}"; do
    row+=" ${rate[$b-straight]} | ${rate[$b-rotated]} |"
  done
  row+=" ${vtk[$n]} |"
  if [ "${#backends[@]}" -ge 2 ]; then
    a=${backends[0]} c=${backends[1]}
    row+=" $(python3 -c "print(f'{${rate[$a-straight]} / ${rate[$c-straight]}:.1f}')") | $(python3 -c "print(f'{${rate[$a-rotated]} / ${rate[$c-rotated]}:.1f}')") |"
  fi
  echo "$row"
  unset rate
done
echo
echo "| window/level only (--bench-window, N = 45) | pairs/s |"
echo "|---|---|"
t=$(python3 -c "print(45 * $spacing / 3)")
for b in "${backends[@]}"; do
  echo "| $b | $(bench "$b" "{\"slab\": {\"thickness_mm\": $t, \"samples_per_slice\": 3}}" --bench-window) |"
done
