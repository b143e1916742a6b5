#!/usr/bin/env bash
# CPU milliseconds a pair of slabcast-render binaries, compared on one view: one render thread, the
# process's user + system time for N + 2 pairs less that for 2 (start-up and the volume's load cancel
# out), binaries alternating for ROUNDS rounds, medians. CPU time, not wall time, so that a shared
# machine's other work moves it little: what the kernel parts' comparisons in server/render/README.md
# were measured with.
# Usage: server/scripts/cpu-ms-per-pair.sh VIEW_JSON BINARY...
#   VOLUME (default phantom), PAIRS (default 60), ROUNDS (default 5), BACKEND (default cpu).
set -euo pipefail
view=${1:?usage: cpu-ms-per-pair.sh VIEW_JSON BINARY...}
shift
[ $# -ge 1 ] || { echo "usage: cpu-ms-per-pair.sh VIEW_JSON BINARY..." >&2; exit 2; }
volume=${VOLUME:-phantom}
pairs=${PAIRS:-60}
rounds=${ROUNDS:-5}
backend=${BACKEND:-cpu}

cpu_seconds() {  # binary, pairs -> user + system seconds
    local t
    t=$( { SLABCAST_CPU_THREADS=1 /usr/bin/time -f "%U %S" "$1" --backend "$backend" --volume "$volume" \
        --view "$view" --bench --bench-pairs "$2" --bench-seconds 600 --quiet >/dev/null; } 2>&1 | tail -1)
    awk '{print $1 + $2}' <<<"$t"
}

declare -A samples
for _ in $(seq "$rounds"); do
    for exe in "$@"; do
        a=$(cpu_seconds "$exe" 2)
        b=$(cpu_seconds "$exe" $((pairs + 2)))
        samples[$exe]+="$(awk -v a="$a" -v b="$b" -v n="$pairs" 'BEGIN {printf "%.3f", (b - a) * 1000 / n}') "
    done
done
printf '| binary | CPU ms a pair (median) | rounds |\n|---|---:|---|\n'
for exe in "$@"; do
    median=$(tr ' ' '\n' <<<"${samples[$exe]}" | grep . | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}')
    printf '| %s | %.2f | %s|\n' "$exe" "$median" "${samples[$exe]}"
done
