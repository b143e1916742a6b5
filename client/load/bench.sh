#!/usr/bin/env bash
# The issue's streaming bars: slabcast-load with 1, 4 and 16 clients against one slabcast-server on the
# phantom at 512x512, N = 9 and 45 planes, raw and JPEG final pairs, next to slabcast-render --bench
# for the same kind of view; then a window/level drag against --bench-window.
# Usage: client/load/bench.sh BUILD_DIR [SECONDS_PER_RUN] [OUT_DIR]
set -euo pipefail
build=${1:?usage: bench.sh BUILD_DIR [SECONDS] [OUT_DIR]}
seconds=${2:-8}
out=${3:-$build/load-bench}
mkdir -p "$out"
server=$build/server/app-server/slabcast-server
load=$build/client/load/slabcast-load
render=$build/server/app/slabcast-render

"$server" --port 0 --volume phantom --log-level warn >"$out/server.out" 2>"$out/server.err" &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 600); do grep -q "ready port=" "$out/server.out" 2>/dev/null && break; sleep 0.1; done
port=$(sed -n 's/.*ready port=\([0-9]*\).*/\1/p' "$out/server.out")
[ -n "$port" ] || { echo "server did not start"; cat "$out/server.err"; exit 1; }
echo "server on port $port: $(head -1 "$out/server.out")"

for n in 9 45; do
  t=$(python3 -c "print($n * 2.5 / 3)")  # N = round(t * 3 / 2.5) with the phantom's 2.5 mm slices
  view="{\"slab\": {\"thickness_mm\": $t}, \"rotation\": {\"y_deg\": 10}}"
  "$render" --volume phantom --view "$view" --bench --bench-seconds "$seconds" --quiet 2>/dev/null | tail -1 >"$out/render-N$n.json"
  echo "N=$n slabcast-render --bench: $(python3 -c "import json;d=json.load(open('$out/render-N$n.json'));print(f\"{d['pairs_per_s']:.2f} pairs/s, {d['ms_per_pair']:.1f} ms/pair\")")"
  for enc in raw jpeg; do
    for clients in 1 4 16; do
      name="N$n-$enc-c$clients"
      "$load" --port "$port" --clients "$clients" --rate 30 --duration "$seconds" --script rotate \
        --thickness "$t" --samples-per-slice 3 --no-interactive --encoding "$enc" \
        --json "$out/$name.json" --csv "$out/$name.csv" >"$out/$name.txt" || true
      python3 - "$out/$name.json" "$name" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))["total"]
l = d["latency_ms"]
print(f"{sys.argv[2]:>16}: {d['pairs_per_s']:7.2f} pairs/s  p50 {l['p50']:7.1f}  p99 {l['p99']:7.1f}  max {l['max']:7.1f} ms"
      f"  render {d['render_ms_mean']:6.1f} ms  encode {d['encode_ms_mean']:5.1f} ms  coalescing {d['coalescing_ratio']:.2f}"
      f"  wrong {d['wrong_pairs']} unanswered {d['unanswered_commands']} errors {d['errors']}")
PY
    done
  done
done

# Window/level drag: answered from the cached projection.
view='{"slab": {"thickness_mm": 37.5}}'
"$render" --volume phantom --view "$view" --bench-window --bench-seconds "$seconds" --quiet 2>/dev/null | tail -1 >"$out/render-window.json"
echo "window-only slabcast-render --bench-window: $(python3 -c "import json;d=json.load(open('$out/render-window.json'));print(f\"{d['pairs_per_s']:.2f} pairs/s, {d['ms_per_pair']:.1f} ms/pair\")")"
"$load" --port "$port" --clients 1 --rate 200 --duration "$seconds" --script wl-drag --thickness 37.5 \
  --no-interactive --encoding raw --json "$out/wl-drag.json" >"$out/wl-drag.txt" || true
python3 - "$out/wl-drag.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))["total"]
l = d["latency_ms"]
print(f"wl-drag 1 client raw at 200 commands/s: {d['pairs_per_s']:.2f} pairs/s, render {d['render_ms_mean']:.1f} ms, p50 {l['p50']:.1f} p99 {l['p99']:.1f} ms")
PY
curl -s "http://127.0.0.1:$port/metrics" | grep -E "^slabcast_(renders|projection_cache_hits|pairs_sent|pairs_coalesced|render_shares)" || true
