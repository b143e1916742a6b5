#!/usr/bin/env bash
# Rotated against straight, one render thread: for N = 9 and 45 planes, the bench's own median ms a
# pair (slabcast-render --bench) of a straight view and of the same view rotated x 20 / y 15 degrees,
# the two views and the binaries alternating for ROUNDS rounds, medians, and their ratio (issue 25's
# bar: rotated at 0.75 or more of straight). What server/render/README.md's "Rotated views" tables
# were measured with. Wall time of one thread: run it on a quiet machine.
# Usage: server/scripts/rotated-vs-straight.sh BINARY...
#   VOLUME (default phantom), SLICE_MM (the volume's slice spacing, default 2.5: the phantom's),
#   ROUNDS (default 5), VIEW_EXTRA (JSON members added to both views, e.g. ',"window":{"level":100,"width":200}').
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: rotated-vs-straight.sh BINARY..." >&2; exit 2; }
volume=${VOLUME:-phantom}
slice_mm=${SLICE_MM:-2.5}
rounds=${ROUNDS:-5}
extra=${VIEW_EXTRA:-}

ms_per_pair() {  # binary, view, pairs -> the bench's median ms a pair
    SLABCAST_CPU_THREADS=1 "$1" --backend cpu --volume "$volume" --view "$2" --bench --bench-pairs "$3" \
        --bench-seconds 600 --quiet 2>/dev/null | grep -o '"ms_per_pair":[0-9.]*' | cut -d: -f2
}
median() { tr ' ' '\n' | grep . | sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }

printf '| binary | N | straight ms | rotated ms | rotated / straight speed |\n|---|---:|---:|---:|---:|\n'
for n in 9 45; do
    # 3 planes a slice: N planes span N / 3 slices.
    thickness=$(awk -v n="$n" -v mm="$slice_mm" 'BEGIN {print n * mm / 3}')
    base='"image":{"width":512,"height":512},"slab":{"thickness_mm":'$thickness',"samples_per_slice":3}'$extra
    straight="{$base}"
    rotated="{$base,\"rotation\":{\"x_deg\":20,\"y_deg\":15}}"
    pairs=$((n == 9 ? 150 : 40))
    declare -A s=()
    for _ in $(seq "$rounds"); do
        for exe in "$@"; do
            s[$exe.s]+="$(ms_per_pair "$exe" "$straight" "$pairs") "
            s[$exe.r]+="$(ms_per_pair "$exe" "$rotated" "$pairs") "
        done
    done
    for exe in "$@"; do
        ms=$(median <<<"${s[$exe.s]}")
        mr=$(median <<<"${s[$exe.r]}")
        printf '| %s | %d | %.2f | %.2f | %.3f |\n' "$exe" "$n" "$ms" "$mr" "$(awk -v a="$ms" -v b="$mr" 'BEGIN {print a / b}')"
    done
    unset s
done
