#!/usr/bin/env bash
# --render-workers 1 against 2: one slabcast-server on two phantoms (512 x 512 x 100, two seeds), two
# slabcast-load runs at once, one on each volume (so that with 2 workers each volume has a worker of
# its own), every command a new rotation (full casts), final raw pairs only. Prints one table row per
# backend and worker count: both runs' pairs/s summed, latency, the server's CPU a pair, and each
# worker's renders and busy share from /metrics (busy seconds over the wall time between the scrapes
# before and after the runs).
# Usage: server/session/bench-workers.sh BUILD_DIR [SECONDS] [BACKENDS] [OUT_DIR]
#   BACKENDS: e.g. "cpu gl" (the default); SPLIT_CORES=1 pins the server to the first half of the
#   cores and the load testers to the other half (default 0: all share every core).
set -euo pipefail
source "$(dirname "$0")/start-server.sh"
build=${1:?usage: bench-workers.sh BUILD_DIR [SECONDS] [BACKENDS] [OUT_DIR]}
seconds=${2:-8}
backends=${3:-cpu gl}
out=${4:-$build/workers-bench}
mkdir -p "$out"
load=$build/client/load/slabcast-load
# shellcheck source=split-cores.sh
. "$(dirname "$0")/split-cores.sh"
echo "$(nproc) cores, load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| backend | workers | pairs/s (both runs) | p50 ms | p99 ms | server CPU ms a pair | renders by worker | busy by worker | wrong / errors |"
echo "|---|---:|---:|---:|---:|---:|---|---|---|"
for backend in $backends; do
  for workers in 1 2; do
    tag="$backend-w$workers"
    ON_SERVER=("${on_server[@]}")
    start_server "$build" "$out/$tag.server" --backend "$backend" --render-workers "$workers" \
      --volume phantom --volume phantom:512x512x100:2
    curl -s "http://127.0.0.1:$port/metrics" >"$out/$tag.before.prom"
    t0=$(date +%s.%N)
    args=(--port "$port" --clients 2 --rate 30 --duration "$seconds" --script rotate --thickness 7.5 --samples-per-slice 3
      --no-interactive --encoding raw)
    "${on_load[@]}" "$load" "${args[@]}" --volume phantom --json "$out/$tag.a.json" >"$out/$tag.a.txt" &
    a=$!
    "${on_load[@]}" "$load" "${args[@]}" --volume phantom-512x512x100-2 --json "$out/$tag.b.json" >"$out/$tag.b.txt" || true
    wait $a || true
    curl -s "http://127.0.0.1:$port/metrics" >"$out/$tag.after.prom"
    t1=$(date +%s.%N)
    kill $pid
    wait $pid || true
    python3 - "$backend" "$workers" "$out/$tag" "$t0" "$t1" <<'PY'
import json, re, sys
backend, workers, base = sys.argv[1], int(sys.argv[2]), sys.argv[3]
wall = float(sys.argv[5]) - float(sys.argv[4])  # between the two scrapes: the runs and their drains
runs = [json.load(open(f"{base}.{x}.json")) for x in "ab"]
def scrape(path):
    text = open(path).read()
    per = {}
    for name in ("renders_total", "busy_seconds_total"):
        per[name] = {int(m[1]): float(m[2]) for m in re.finditer(r'slabcast_worker_' + name + r'\{worker="(\d+)",device="[^"]*"\} ([0-9.e+-]+)', text)}
    cpu = float(re.search(r"\nprocess_cpu_seconds_total ([0-9.e+-]+)", text)[1])
    return per, cpu
before, cpu0 = scrape(base + ".before.prom")
after, cpu1 = scrape(base + ".after.prom")
pairs_s = sum(r["total"]["pairs_per_s"] for r in runs)
pairs = sum(r["total"]["pairs"] for r in runs)
p50 = max(r["total"]["latency_ms"]["p50"] for r in runs)
p99 = max(r["total"]["latency_ms"]["p99"] for r in runs)
renders = [after["renders_total"][w] - before["renders_total"].get(w, 0) for w in sorted(after["renders_total"])]
busy = [100 * (after["busy_seconds_total"][w] - before["busy_seconds_total"].get(w, 0)) / wall for w in sorted(after["busy_seconds_total"])]
wrong = sum(r["total"]["wrong_pairs"] for r in runs)
errors = sum(r["total"]["errors"] for r in runs)
print(f"| {backend} | {workers} | {pairs_s:.1f} | {p50:.0f} | {p99:.0f} | {1000 * (cpu1 - cpu0) / max(pairs, 1):.1f} |"
      f" {' / '.join(f'{x:.0f}' for x in renders)} | {' / '.join(f'{x:.0f} %' for x in busy)} | {wrong} / {errors} |")
PY
  done
done
