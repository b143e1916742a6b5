# Sourced by the drag benches (drag-bench.sh, verify-drag.sh): starts one slabcast-server on a free
# loopback port and sets pid and port. Usage: start_server BUILD_DIR VOLUME OUT_DIR (BACKEND from the
# environment, optional); the server's stdout and stderr go to OUT_DIR/server.out and server.err.
start_server() {
  local build=$1 volume=$2 out=$3
  local backend=()
  [ -n "${BACKEND:-}" ] && backend=(--backend "$BACKEND")
  "$build/server/app-server/slabcast-server" "${backend[@]}" --port 0 --volume "$volume" --log-level warn \
    >"$out/server.out" 2>"$out/server.err" &
  pid=$!
  for _ in $(seq 600); do grep -q "ready port=" "$out/server.out" 2>/dev/null && break; sleep 0.1; done
  port=$(sed -n 's/.*ready port=\([0-9]*\).*/\1/p' "$out/server.out")
  [ -n "$port" ] || { echo "server did not start"; cat "$out/server.err"; exit 1; }
}
