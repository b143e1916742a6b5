#!/usr/bin/env bash
# `systemd-analyze verify` of deploy/slabcast.service, with its ExecStart pointed at the built server
# (verify checks that the program exists). Any message from verify fails: it reports unknown keys and
# bad values as warnings and still exits 0. Also checks the promises the unit makes: restart on
# failure, a dedicated user, the configuration file. Exit 77 without systemd-analyze.
# Usage: check-systemd-unit.sh REPO_ROOT SERVER_BINARY
set -euo pipefail
root=${1:?usage: check-systemd-unit.sh REPO_ROOT SERVER_BINARY}
server=${2:?usage: check-systemd-unit.sh REPO_ROOT SERVER_BINARY}
unit=$root/deploy/slabcast.service
if ! command -v systemd-analyze >/dev/null; then
  echo "SKIP: systemd-analyze is not installed"
  exit 77
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
sed "s|/usr/local/bin/slabcast-server|$server|" "$unit" > "$scratch/slabcast.service"
out=$(systemd-analyze verify --man=no "$scratch/slabcast.service" 2>&1) || { echo "$out"; exit 1; }
if [ -n "$out" ]; then
  echo "systemd-analyze verify complained:"
  echo "$out"
  exit 1
fi
for promise in '^Restart=on-failure$' '^DynamicUser=yes$' '--config /etc/slabcast/slabcast.conf' \
               '^NoNewPrivileges=yes$' '^ProtectSystem=strict$'; do
  grep -qe "$promise" "$unit" || { echo "deploy/slabcast.service lacks $promise"; exit 1; }
done
echo "systemd-analyze verify: no complaint"
