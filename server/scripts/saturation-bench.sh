#!/usr/bin/env bash
# Issue 24 part 3's bar for the server's own cost, in one run: slabcast-render --bench-views over a
# run's views, and slabcast-server under CLIENTS saturating slabcast-load clients sending those views
# (each command a new slab centre, interactive pairs off, lossless zstd_delta finals), alternating for
# ROUNDS rounds; medians. The server's CPU is read from /proc/PID/stat (and per thread from
# /proc/PID/task/*/stat) before and after each load run, the bench's from its own getrusage, so a
# shared machine's other work moves them little. Prints pairs/s of both, their ratio, CPU ms a pair
# of both, their ratio, and where the server's CPU went by thread.
# Usage: server/scripts/saturation-bench.sh BUILD_DIR [SECONDS] [ROUNDS] [OUT_DIR]
#   SERVERS="LABEL=BUILD_DIR[:OPTION,...] ..." compares several servers' builds (or options, comma
#   separated) in the same run, each after the benches in every round (default "this=BUILD_DIR");
#   the benches and slabcast-load are BUILD_DIR's.
#   INTERACTIVE=1: the server's default interactive pairs and the reading-room script instead
#   (final pairs only after a pause), where the error calibration has pairs to measure.
#   VOLUME (default phantom:512x512x108, the issue's head CT's grid), N (planes, default 9),
#   CLIENTS (8), RATE (commands a second per client, 150), WIDTH (512), BACKEND (cpu),
#   SERVER_ARGS (more slabcast-server options, e.g. "--no-idle-calibration"),
#   SPLIT_CORES (0: everything shares every core; 1: server and bench on the first half of the
#   cores, slabcast-load on the rest, like clients on other machines).
set -euo pipefail
build=${1:?usage: saturation-bench.sh BUILD_DIR [SECONDS] [ROUNDS] [OUT_DIR]}
seconds=${2:-6}
rounds=${3:-3}
out=${4:-$build/saturation-bench}
volume=${VOLUME:-phantom:512x512x108}
planes=${N:-9}
clients=${CLIENTS:-8}
rate=${RATE:-150}
width=${WIDTH:-512}
read -r -a server_args <<<"${SERVER_ARGS:-}"
mkdir -p "$out"
here=$(dirname "$0")
load=$build/client/load/slabcast-load
render=$build/server/app-render/slabcast-render

# shellcheck source=split-cores.sh
. "$(dirname "$0")/split-cores.sh"
backend=(--backend "${BACKEND:-cpu}")

# N = thickness * samples_per_slice / slice spacing, with 3 samples a slice.
spacing=$("$render" "${backend[@]}" --volume "$volume" --view '{}' --bench --bench-pairs 1 --bench-seconds 0.01 \
  --quiet 2>/dev/null | tail -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["volume"]["spacing_mm"][2])')
thickness=$(python3 -c "print($planes * $spacing / 3)")
view="{\"image\": {\"width\": $width, \"height\": $width}}"
args=(--clients "$clients" --rate "$rate" --duration "$seconds" --thickness "$thickness"
  --samples-per-slice 3 --width "$width" --height "$width" --encoding zstd_delta)
if [ "${INTERACTIVE:-0}" = 1 ]; then
  args+=(--script reading-room)
else
  args+=(--script slab-scroll --no-interactive)
fi

read -r -a servers <<<"${SERVERS:-this=$build}"
# shellcheck disable=SC2034  # read by start_server
ON_SERVER=("${on_server[@]}")
# shellcheck source=server/scripts/start-server.sh
source "$here/start-server.sh"
pid=
trap 'if [ -n "$pid" ]; then kill "$pid" 2>/dev/null || true; fi' EXIT
echo "$volume, N = $planes (slab $thickness mm), $width x $width an eye, $clients clients x $rate commands/s," \
  "${seconds} s x $rounds rounds, cores: ${on_server[*]:-all} / load ${on_load[*]:-all}; servers: ${servers[*]}"

# Every thread's name, user and system ticks: "tid comm ticks" lines (comm may hold spaces: it is
# the text between the first "(" and the last ")").
threads() {
  for f in /proc/"$pid"/task/*/stat; do
    python3 - "$f" <<'PY' 2>/dev/null || true
import sys
s = open(sys.argv[1]).read()
comm = s[s.index("(") + 1:s.rindex(")")].replace(" ", "_")
rest = s[s.rindex(")") + 2:].split()
print(sys.argv[1].split("/")[4], comm, int(rest[11]) + int(rest[12]))
PY
  done
}

for round in $(seq "$rounds"); do
  first=$((round * 1000000))
  "$load" "${args[@]}" --first-index "$first" --print-views >"$out/views-$round.jsonl"
  "${on_server[@]}" "$render" "${backend[@]}" --volume "$volume" --view "$view" --bench-views "$out/views-$round.jsonl" \
    --bench-seconds "$seconds" --bench-pairs 100000 --quiet 2>/dev/null | tail -1 >"$out/bench-$round.json"
  # The same with each pair encoded as the server's encoder does: the CPU a pair the server cannot avoid.
  "${on_server[@]}" "$render" "${backend[@]}" --volume "$volume" --view "$view" --bench-views "$out/views-$round.jsonl" \
    --bench-seconds "$seconds" --bench-pairs 100000 --bench-encoding zstd_delta --quiet 2>/dev/null |
    tail -1 >"$out/bench-encoded-$round.json"
  for entry in "${servers[@]}"; do
    label=${entry%%=*}
    spec=${entry#*=}
    dir=${spec%%:*}
    extra=()
    [ "$spec" != "$dir" ] && IFS=, read -r -a extra <<<"${spec#*:}"
    start_server "$dir" "$out/server-$label" "${backend[@]}" --volume "$volume" --max-commands-per-s 5000 \
      --command-burst 500 "${server_args[@]}" "${extra[@]}"
    threads >"$out/threads-before-$label-$round.txt"
    "${on_load[@]}" "$load" --port "$port" "${args[@]}" --first-index "$first" --json "$out/load-$label-$round.json" \
      >"$out/load-$label-$round.txt" || echo "round $round, $label: slabcast-load was not clean ($out/load-$label-$round.txt)"
    threads >"$out/threads-after-$label-$round.txt"
    curl -s "http://127.0.0.1:$port/metrics" >"$out/metrics-$label-$round.txt" || true
    kill "$pid"
    wait "$pid" 2>/dev/null || true
    pid=
  done
done

python3 - "$out" "$rounds" "$(getconf CLK_TCK)" "${servers[@]}" <<'PY'
import json, re, statistics, sys
out, rounds, tck = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
labels = [e.split("=", 1)[0] for e in sys.argv[4:]]

def ticks(path):
    t = {}
    for line in open(path):
        tid, comm, n = line.split()
        t[tid] = (comm, int(n))
    return t

def metric(path, name, labels=""):
    total = 0.0
    for line in open(path):
        if re.match(name + r"(\{| )", line) and labels in line:
            total += float(line.split()[-1])
    return total

rows, by_thread = [], {}
for r in range(1, rounds + 1):
    b = json.load(open(f"{out}/bench-{r}.json"))
    be = json.load(open(f"{out}/bench-encoded-{r}.json"))
    for label in labels:
        j = json.load(open(f"{out}/load-{label}-{r}.json"))
        before = ticks(f"{out}/threads-before-{label}-{r}.txt")
        after = ticks(f"{out}/threads-after-{label}-{r}.txt")
        pairs = j["total"]["pairs"]
        cpu_ms = {}
        for tid, (comm, n) in after.items():
            cpu_ms[comm] = cpu_ms.get(comm, 0) + (n - before.get(tid, (comm, 0))[1]) * 1e3 / tck
        total = sum(cpu_ms.values())
        for comm, ms in cpu_ms.items():
            by_thread.setdefault(label, {}).setdefault(comm, []).append(ms / max(pairs, 1))
        m = f"{out}/metrics-{label}-{r}.txt"
        render_s = metric(m, "slabcast_render_seconds_sum")
        shown_s = metric(m, "slabcast_calibration_seconds_total", 'kind="shown"')
        idle_s = metric(m, "slabcast_calibration_seconds_total", 'kind="idle"')
        rows.append({"label": label, "round": r, "bench_pps": b["pairs_per_s"], "bench_cpu": b["cpu_ms_per_pair"],
                     "bench_enc_cpu": be["cpu_ms_per_pair"],
                     "server_pps": j["total"]["pairs_per_s"], "server_cpu": total / max(pairs, 1),
                     "wrong": j["total"]["wrong_pairs"], "errors": j["total"]["errors"],
                     "encode_ms": j["total"]["encode_ms_mean"], "render_ms": j["total"]["render_ms_mean"],
                     "kb": j["total"].get("bytes_per_pair", 0) / 1e3,
                     "shown": 100 * shown_s / render_s if render_s > 0 else 0.0,
                     "idle": 100 * idle_s / render_s if render_s > 0 else 0.0,
                     "load_cpu": j["resources"].get("load_cpu_ms_per_pair", float("nan"))})
print("| server | round | bench pairs/s | server pairs/s | ratio | bench CPU ms a pair | server CPU ms a pair | ratio "
      "| bench + encode CPU ms a pair | server's ratio to it "
      "| render / encode ms (headers) | KB a pair | calibration % of render time: shown / idle | slabcast-load CPU ms a pair | wrong / errors |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---|")
def line(x, name):
    print(f"| {x['label']} | {name} | {x['bench_pps']:.1f} | {x['server_pps']:.1f} | {x['server_pps'] / x['bench_pps']:.2f} "
          f"| {x['bench_cpu']:.2f} | {x['server_cpu']:.2f} | {x['server_cpu'] / x['bench_cpu']:.2f} "
          f"| {x['bench_enc_cpu']:.2f} | {x['server_cpu'] / x['bench_enc_cpu']:.2f} "
          f"| {x['render_ms']:.2f} / {x['encode_ms']:.2f} | {x['kb']:.1f} | {x['shown']:.2f} / {x['idle']:.2f} | {x['load_cpu']:.2f} "
          f"| {x['wrong']} / {x['errors']} |")
for x in rows:
    line(x, str(x["round"]))
for label in labels:
    mine = [x for x in rows if x["label"] == label]
    med = {k: statistics.median(x[k] for x in mine) for k in mine[0] if k not in ("label", "round")}
    # The ratios of the medians would mix rounds: the median of each round's ratio is printed.
    med["label"] = label
    med["wrong"], med["errors"] = sum(x["wrong"] for x in mine), sum(x["errors"] for x in mine)
    ratio_pps = statistics.median(x["server_pps"] / x["bench_pps"] for x in mine)
    ratio_cpu = statistics.median(x["server_cpu"] / x["bench_cpu"] for x in mine)
    ratio_enc = statistics.median(x["server_cpu"] / x["bench_enc_cpu"] for x in mine)
    line(med, "median")
    print(f"|   | median of the rounds' ratios | | | {ratio_pps:.2f} | | | {ratio_cpu:.2f} | | {ratio_enc:.2f} | | | | | |")
for label in labels:
    v = by_thread[label]
    print(f"{label}: server CPU ms a pair by thread (median over rounds): " + ", ".join(
        f"{comm} {statistics.median(ms):.2f}" for comm, ms in sorted(v.items(), key=lambda kv: -statistics.median(kv[1]))))
PY
