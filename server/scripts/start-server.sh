# The one place the shell scripts start slabcast-server and read its readiness line (the C++ tests:
# tests/support/ServerProcess.cpp; the JavaScript ones: tests/e2e/ServerLauncher.mjs). Sourced.
#   start_server BUILD_DIR OUT_PREFIX [SERVER_ARGS...]
# starts BUILD_DIR/server/app-server/slabcast-server --port 0 --log-level warn SERVER_ARGS on a free
# loopback port (prefixed with "${ON_SERVER[@]}", e.g. taskset, when that array is set), its stdout
# and stderr in OUT_PREFIX.out and OUT_PREFIX.err, waits at most 60 s for "ready port=N" and sets pid
# and port; exits 1 with the server's log when it does not come.
start_server() {
  local build=$1 prefix=$2
  shift 2
  local launcher=()
  if declare -p ON_SERVER > /dev/null 2>&1; then
    launcher=("${ON_SERVER[@]}")
  fi
  "${launcher[@]}" "$build/server/app-server/slabcast-server" --port 0 --log-level warn "$@" \
    > "$prefix.out" 2> "$prefix.err" &
  pid=$!
  for _ in $(seq 600); do grep -q "ready port=" "$prefix.out" 2> /dev/null && break; sleep 0.1; done
  port=$(sed -n 's/.*ready port=\([0-9]*\).*/\1/p' "$prefix.out")
  [ -n "$port" ] || {
    echo "server did not start"
    cat "$prefix.err"
    kill "$pid" 2> /dev/null || true
    exit 1
  }
}

# Sets the array backend to (--backend "$BACKEND") when BACKEND is set, else empties it: how the
# scripts hand their BACKEND=cpu|gl to the server and the benches.
backend_from_env() {
  backend=()
  if [ -n "${BACKEND:-}" ]; then
    # shellcheck disable=SC2034  # read by the scripts that source this file
    backend=(--backend "$BACKEND")
  fi
}
