#!/usr/bin/env bash
# Runs ViewerWindowTest RUNS times in a row, optionally while the CPUs are kept busy, and reports how
# many passed and how long each took (min/median/max). Not part of ctest: it shows that the test does
# not depend on timing (issue 11, defect 4).
# Usage: tests/e2e/repeat-under-load.sh BUILD_DIR [RUNS (20)] [LOAD_WORKERS (0: none)]
# Load: stress-ng --cpu LOAD_WORKERS when it is installed (apt-get install stress-ng), otherwise as
# many busy shell loops. Every run has a 150 s timeout (ctest's for this test) and the load stops with
# the script, however it ends.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)  # tests/scripts/ -> the repository
build=$(cd "${1:?usage: $0 BUILD_DIR [RUNS] [LOAD_WORKERS]}" && pwd)
runs=${2:-20}
workers=${3:-0}
viewer=$build/client/native/slabcast-view
server=$build/server/app-server/slabcast-server
for f in "$viewer" "$server"; do
  [[ -x $f ]] || { echo "missing $f (build slabcast-view and slabcast-server)" >&2; exit 2; }
done

load_pids=()
stop_load() {
  for p in "${load_pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${load_pids[@]}"; do wait "$p" 2>/dev/null || true; done
  load_pids=()
}
trap stop_load EXIT
# The load never outlives a generous bound on the whole loop, even if the trap cannot run.
bound_s=$((runs * 150 + 60))
if ((workers > 0)); then
  if command -v stress-ng >/dev/null; then
    stress-ng --cpu "$workers" --timeout "${bound_s}s" --quiet &
    load_pids+=($!)
    echo "load: stress-ng --cpu $workers"
  else
    for ((i = 0; i < workers; i++)); do
      timeout "$bound_s" bash -c 'while :; do :; done' &
      load_pids+=($!)
    done
    echo "load: $workers busy shell loops"
  fi
fi

log_dir=$(mktemp -d /tmp/viewer-window-repeat.XXXXXX)
passed=0
times=()
for ((run = 1; run <= runs; run++)); do
  start=$EPOCHREALTIME
  # Its own process group (set -m), so that whatever a run leaves (Xvfb, viewer, server) goes with it;
  # not its own session, which would give it its own scheduler autogroup, sheltered from the load.
  set -m
  (cd "$root/tests/e2e" && exec timeout -k 5 150 node ViewerWindowTest.mjs "$viewer" "$server") \
    >"$log_dir/run-$run.log" 2>&1 &
  test_pid=$!
  set +m
  rc=0
  wait "$test_pid" || rc=$?
  kill -TERM -- "-$test_pid" 2>/dev/null || true
  seconds=$(awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN {print b - a}')
  times+=("$seconds")
  if ((rc == 0)); then
    passed=$((passed + 1))
    printf 'run %2d: ok   %6.1f s\n' "$run" "$seconds"
  else
    printf 'run %2d: FAIL %6.1f s (exit %d; %s)\n' "$run" "$seconds" "$rc" "$log_dir/run-$run.log"
    grep -E '^FAIL' "$log_dir/run-$run.log" | head -5 || true
  fi
done
stop_load
sorted=$(printf '%s\n' "${times[@]}" | sort -n)
min=$(head -1 <<<"$sorted")
max=$(tail -1 <<<"$sorted")
median=$(awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}' <<<"$sorted")
printf '%d of %d passed; seconds a run: min %.1f, median %.1f, max %.1f (logs in %s)\n' \
  "$passed" "$runs" "$min" "$median" "$max" "$log_dir"
((passed == runs))
