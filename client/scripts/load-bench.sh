#!/usr/bin/env bash
# The issue's streaming bars: slabcast-load with 1, 4 and 16 clients against one slabcast-server on the
# phantom at 512x512, N = 9 and 45 planes, raw and JPEG final pairs, next to slabcast-render
# --bench-views over the very views each run sends (slabcast-load --print-views); then a window/level
# drag against --bench-window. The server's CPU a pair (from /metrics) against the bench's says what
# streaming costs the server apart from the load tester's share of the machine.
# Usage: [BACKEND=cpu|gl] client/load/bench.sh BUILD_DIR [SECONDS_PER_RUN] [OUT_DIR]
#   BACKEND: the server's and the benches' renderer (default: theirs, auto)
set -euo pipefail
build=${1:?usage: bench.sh BUILD_DIR [SECONDS] [OUT_DIR]}
seconds=${2:-8}
out=${3:-$build/load-bench}
mkdir -p "$out"
# The load tester gets cores of its own (half of them; SPLIT_CORES=0 shares them all), so that it is
# like clients on other machines: the server and the reference benches run on the other half.
ncpu=$(nproc)
if [ "${SPLIT_CORES:-1}" = 1 ] && [ "$ncpu" -ge 2 ]; then
  first=$((ncpu / 2))
  on_server=(taskset -c "0-$((first - 1))")
  on_load=(taskset -c "$first-$((ncpu - 1))")
  echo "server and benches on cores 0-$((first - 1)), slabcast-load on cores $first-$((ncpu - 1))"
else
  on_server=()
  on_load=()
  echo "server, benches and slabcast-load share all $ncpu cores"
fi
load=$build/client/load/slabcast-load
render=$build/server/app-render/slabcast-render

# The command-rate limit is raised so that the 1000 commands/s drag below is not refused.
source "$(dirname "$0")/../../server/scripts/start-server.sh"
backend_from_env
ON_SERVER=("${on_server[@]}")
start_server "$build" "$out/server" "${backend[@]}" --volume phantom --max-commands-per-s 5000 --command-burst 500
trap 'kill $pid 2>/dev/null || true' EXIT
echo "server on port $port: $(head -1 "$out/server.out")"

for n in 9 45; do
  t=$(python3 -c "print($n * 2.5 / 3)")  # N = round(t * 3 / 2.5) with the phantom's 2.5 mm slices
  view="{\"slab\": {\"thickness_mm\": $t}, \"rotation\": {\"y_deg\": 10}}"
  "${on_server[@]}" "$render" "${backend[@]}" --volume phantom --view "$view" --bench --bench-seconds "$seconds" --quiet 2>/dev/null | tail -1 >"$out/render-N$n.json"
  echo "N=$n slabcast-render --bench (one view, y 10 degrees): $(python3 -c "import json;d=json.load(open('$out/render-N$n.json'));print(f\"{d['pairs_per_s']:.2f} pairs/s, {d['ms_per_pair']:.1f} ms/pair\")")"
  for clients in 1 4 16; do
    # About the same total command rate for 1, 4 and 16 clients (100, 120, 160 a second), above the
    # render rate, so each run saturates the render thread and measures the server; the load tester's
    # own CPU (it shares the machine) stays about the same from run to run.
    rate=$(case $clients in 1) echo 100;; 4) echo 30;; *) echo 10;; esac)
    args=(--clients "$clients" --rate "$rate" --duration "$seconds" --script rotate --thickness "$t" --samples-per-slice 3)
    # The same views, rendered back to back without streaming: the reference rate for this run.
    "$load" "${args[@]}" --print-views >"$out/views-N$n-c$clients.jsonl"
    "${on_server[@]}" "$render" "${backend[@]}" --volume phantom --bench-views "$out/views-N$n-c$clients.jsonl" --bench-seconds "$seconds" \
      --bench-pairs 100000 --quiet 2>/dev/null | tail -1 >"$out/render-N$n-c$clients.json"
    for enc in raw jpeg; do
      "${on_load[@]}" "$load" --port "$port" "${args[@]}" --no-interactive --encoding "$enc" \
        --json "$out/N$n-$enc-c$clients.json" --csv "$out/N$n-$enc-c$clients.csv" >"$out/N$n-$enc-c$clients.txt" || true
    done
    "${on_server[@]}" "$render" "${backend[@]}" --volume phantom --bench-views "$out/views-N$n-c$clients.jsonl" --bench-seconds "$seconds" \
      --bench-pairs 100000 --quiet 2>/dev/null | tail -1 >"$out/render-N$n-c$clients-again.json"
    for enc in raw jpeg; do
      name="N$n-$enc-c$clients"
      python3 - "$out/$name.json" "$name" "$out/render-N$n-c$clients.json" "$out/render-N$n-c$clients-again.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
b = json.load(open(sys.argv[3]))
# The same views' bench, run before the raw and JPEG runs and again after them: this machine's rates
# drift 10 to 20 % between runs, so the rate compared with is their mean and both are shown.
again = json.load(open(sys.argv[4]))
bench_rate = (b["pairs_per_s"] + again["pairs_per_s"]) / 2
bench_cpu = (b["cpu_ms_per_pair"] + again["cpu_ms_per_pair"]) / 2
d, r = j["total"], j["resources"]
busy = d["pairs_per_s"] * d["render_ms_mean"] / 10  # % of the render thread's time spent rendering
l = d["latency_ms"]
srv = r.get("server", {})
bar = 2 * d["render_ms_mean"] + 20
beyond = d["latency_beyond_two_renders_ms"]
lcpu = r.get("load_cpu_ms_per_pair", float("nan"))
print(f"{sys.argv[2]:>14}: {d['pairs_per_s']:6.2f} pairs/s = {100 * d['pairs_per_s'] / bench_rate:5.1f} % of the same views' bench ({b['pairs_per_s']:.2f}, {again['pairs_per_s']:.2f});"
      f" render thread busy {busy:5.1f} %;"
      f" CPU a pair: server {srv.get('cpu_ms_per_pair', float('nan')):5.1f} ms, bench {bench_cpu:5.1f} ms, slabcast-load {lcpu:4.1f} ms;"
      f" render {d['render_ms_mean']:5.1f} encode {d['encode_ms_mean']:4.1f} ms; p50 {l['p50']:6.1f} p99 {l['p99']:6.1f} (2 renders + 20: {bar:5.1f}) max {l['max']:6.1f} ms,"
      f" beyond two renders p99 {beyond['p99']:5.1f} ms;"
      f" coalescing {d['coalescing_ratio']:.2f}; wrong {d['wrong_pairs']} unanswered {d['unanswered_commands']} errors {d['errors']}")
PY
    done
  done
done

# Window/level drag: answered from the cached projection.
view='{"slab": {"thickness_mm": 37.5}}'
"${on_server[@]}" "$render" "${backend[@]}" --volume phantom --view "$view" --bench-window --bench-seconds "$seconds" --quiet 2>/dev/null | tail -1 >"$out/render-window.json"
echo "window-only slabcast-render --bench-window: $(python3 -c "import json;d=json.load(open('$out/render-window.json'));print(f\"{d['pairs_per_s']:.2f} pairs/s, {d['ms_per_pair']:.1f} ms/pair\")")"
half='{"slab": {"thickness_mm": 37.5}, "image": {"width": 256, "height": 256}}'
"${on_server[@]}" "$render" "${backend[@]}" --volume phantom --view "$half" --bench-window --bench-seconds "$seconds" --quiet 2>/dev/null | tail -1 >"$out/render-window-half.json"
echo "window-only, 256 x 256 (the interactive size): $(python3 -c "import json;d=json.load(open('$out/render-window-half.json'));print(f\"{d['pairs_per_s']:.2f} pairs/s, {d['ms_per_pair']:.2f} ms/pair\")")"
# 240 commands/s (a fast mouse) and 1000 (a saturating script), final pairs only (raw) and with the
# default interactive pairs; the server's CPU a pair says what the drag costs it, apart from the load
# tester's share of the two cores.
for run in "240 raw final" "1000 raw final" "1000 zstd_delta final" "240 raw interactive" "1000 raw interactive"; do
  set -- $run
  extra=()
  [ "$3" = final ] && extra=(--no-interactive)
  "${on_load[@]}" "$load" --port "$port" --clients 1 --rate "$1" --duration "$seconds" --script wl-drag --thickness 37.5 \
    --encoding "$2" "${extra[@]}" --json "$out/wl-drag-$1-$2-$3.json" >"$out/wl-drag-$1-$2-$3.txt" || true
  python3 - "$out/wl-drag-$1-$2-$3.json" "$run" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
d, r = j["total"], j["resources"]
l = d["latency_ms"]
srv = r.get("server", {})
print(f"wl-drag {sys.argv[2]:>22}: {d['pairs_per_s']:7.1f} pairs/s for {d['commands'] / max(d['seconds'], 1e-9):6.1f} commands/s,"
      f" p50 {l['p50']:5.1f} p99 {l['p99']:5.1f} ms, render {d['render_ms_mean']:.2f} encode {d['encode_ms_mean']:.2f} ms;"
      f" CPU a pair: server {srv.get('cpu_ms_per_pair', float('nan')):.2f} ms, slabcast-load {r['load_cpu_ms_per_pair']:.2f} ms;"
      f" cached {srv.get('projection_cache_hits', 0):.0f}/{srv.get('renders', 0):.0f} renders; wrong {d['wrong_pairs']} errors {d['errors']}")
PY
done
curl -s "http://127.0.0.1:$port/metrics" | grep -E "^slabcast_(renders|projection_cache_hits|pairs_sent|pairs_coalesced|pairs_replaced|render_shares)" || true
