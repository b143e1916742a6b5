#!/usr/bin/env bash
# Issue 9's "reported error within 20 % of an independent measurement": one client drags against one
# slabcast-server with adaptive interactive quality (interactive_target_ms 33, N = 45), twice. The
# first drag ends in a final pair of the view its last interactive pair showed, which measures that
# setting's error on this volume (session/ErrorCalibration.hpp); the second drag's pairs are saved
# as they arrive (slabcast-load --save-pairs) and slabcast-bench verify-pairs measures them against
# the float64 reference, beside the error each pair's header reported.
# Usage: [BACKEND=cpu|gl] [LOAD_ARGS="--max-error-counts 255 ..."] [TARGET_MS=33|none]
#        [CALIBRATE="ARGS;ARGS;..."]
#          server/app-bench/verify-drag.sh BUILD_DIR [VOLUME] [SECONDS] [SCRIPT] [OUT_DIR]
# (TARGET_MS=none LOAD_ARGS="--max-error-counts 255" drags at the ladder's cheapest step.)
# CALIBRATE replaces the first drag by one drag for each ';'-separated set of slabcast-load
# arguments, in turn (instead of LOAD_ARGS, which the second drag keeps): e.g. two fixed settings
# measured before a drag at a third, or a drag ending at a window like the next drag's and then one
# ending at a window that saturates the MIP.
set -euo pipefail
build=${1:?usage: verify-drag.sh BUILD_DIR [VOLUME] [SECONDS] [SCRIPT] [OUT_DIR]}
volume=${2:-phantom}
seconds=${3:-10}
script=${4:-slab-scroll}
out=${5:-$(mktemp -d)}
mkdir -p "$out"
trap 'kill $pid 2>/dev/null || true' EXIT
source "$(dirname "$0")/start-server.sh"
backend_from_env
start_server "$build" "$out/server" "${backend[@]}" --volume "$volume"
# N = 45 at 3 planes a slice: a 15-slice slab; THICKNESS_MM is 15 slice spacings of the volume.
thickness=${THICKNESS_MM:-37.5}
target=()
if [ "${TARGET_MS:-33}" = none ]; then target=(--no-interactive-target); else target=(--interactive-target-ms "${TARGET_MS:-33}"); fi
read -r -a extra <<<"${LOAD_ARGS:-}"
drag() {
  "$build/client/load/slabcast-load" --port "$port" --clients 1 --rate 60 --duration "$seconds" \
    --script "$script" --thickness "$thickness" "${target[@]}" "$@"
}
if [ -n "${CALIBRATE:-}" ]; then
  IFS=';' read -r -a calibrations <<<"$CALIBRATE"
  for i in "${!calibrations[@]}"; do
    read -r -a args <<<"${calibrations[$i]}"
    drag "${args[@]}" --json "$out/first-$i.json" >"$out/first-$i.txt" 2>&1
  done
else
  drag "${extra[@]}" --json "$out/first.json" >"$out/first.txt" 2>&1
fi
# Each step's error as the server reports it on this volume before the second drag, from /metrics.
python3 -c "import sys, urllib.request; sys.stdout.write(urllib.request.urlopen('http://127.0.0.1:$port/metrics').read().decode())" |
  grep '^slabcast_quality_setting' >"$out/metrics-before.txt" || true
rm -rf "$out/pairs"
drag "${extra[@]}" --first-index 100000 --save-pairs "$out/pairs" --save-pairs-per-setting 12 --json "$out/second.json" \
  >"$out/second.txt" 2>&1
"$build/server/app-bench/slabcast-bench" verify-pairs --volume "$volume" --pairs "$out/pairs" \
  --out "$out/verify.json"
