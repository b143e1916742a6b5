#!/usr/bin/env bash
# Issue 9's drag bar: one client drags (slabcast-load --script slab-scroll or wl-drag, 60 commands a
# second, N = 45 planes: a 15-slice slab at 3 planes a slice) against one slabcast-server, three ways:
# adaptive quality (interactive_target_ms 33, the default), the fixed half-size setting, and final
# pairs only. Prints interactive and final pairs/s, latency and the quality steps used (from
# /metrics slabcast_interactive_pairs_total{setting}).
# Usage: [BACKEND=cpu|gl] server/app-bench/drag-bench.sh BUILD_DIR [VOLUME] [SECONDS] [SCRIPT]
set -euo pipefail
build=${1:?usage: drag-bench.sh BUILD_DIR [VOLUME] [SECONDS] [SCRIPT]}
volume=${2:-phantom}
seconds=${3:-10}
script=${4:-slab-scroll}
out=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; rm -rf "$out"' EXIT
source "$(dirname "$0")/start-server.sh"
backend_from_env
start_server "$build" "$out/server" "${backend[@]}" --volume "$volume"
# N = 45 at the default 3 planes a slice: thickness = 15 slices of the volume's z spacing. The
# load tester takes mm; 2.5 mm is the phantom's spacing.
thickness=${THICKNESS_MM:-37.5}
printf '| %-28s | %9s | %11s | %9s | %8s | %8s | %s |\n' "interactive setting" "pairs/s" "interactive/s" "final/s" "p50 ms" "wrong" "steps used"
printf '|------------------------------|-----------|-------------|-----------|----------|----------|-------|\n'
runs=0
run() {
  local label=$1; shift
  runs=$((runs + 1))
  local file=$out/run$runs
  local before after
  before=$(curl -s "http://127.0.0.1:$port/metrics" | grep '^slabcast_interactive_pairs_total{' || true)
  "$build/client/load/slabcast-load" --port "$port" --clients 1 --rate 60 --duration "$seconds" \
    --script "$script" --thickness "$thickness" "$@" --json "$file.json" >"$file.txt" 2>&1 || true
  after=$(curl -s "http://127.0.0.1:$port/metrics" | grep '^slabcast_interactive_pairs_total{' || true)
  local steps
  steps=$(join -j1 <(echo "$before" | sed 's/ /\t/' | sort) <(echo "$after" | sed 's/ /\t/' | sort) -t $'\t' 2>/dev/null |
    awk -F'\t' '{d=$3-$2; if (d>0) {sub(/.*setting="/,"",$1); sub(/".*/,"",$1); printf "%s:%d ", $1, d}}')
  node -e '
    const r = JSON.parse(require("fs").readFileSync(process.argv[1]));
    const t = r.total;
    const secs = t.seconds || 1;
    const pi = t.pairs_interactive, pf = t.pairs_final;
    console.log(`| ${process.argv[2].padEnd(28)} | ${(t.pairs_per_s||0).toFixed(1).padStart(9)} | ${(pi/secs).toFixed(1).padStart(11)} | ${(pf/secs).toFixed(1).padStart(9)} | ${(t.latency_ms.p50||0).toFixed(1).padStart(8)} | ${String(t.wrong_pairs).padStart(8)} | ${process.argv[3]} |`);
  ' "$file.json" "$label" "$steps"
}
run "adaptive, target 33 ms" --interactive-target-ms 33
run "fixed scale 1/2" --interactive-scale 2
run "final pairs only" --no-interactive
