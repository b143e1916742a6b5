#!/usr/bin/env bash
# `nginx -t` of the shipped routing configuration (deploy/nginx/nginx.conf and its includes), as it
# is, from a scratch prefix. Exit 77 (skipped) without nginx. Usage: check-nginx-config.sh REPO_ROOT
set -euo pipefail
root=${1:?usage: check-nginx-config.sh REPO_ROOT}
nginx=$(command -v nginx || echo /usr/sbin/nginx)
if [ ! -x "$nginx" ]; then
  echo "SKIP: nginx is not installed (deploy/install-deps.sh installs nginx-light)"
  exit 77
fi
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
"$nginx" -t -p "$prefix" -e "$prefix/error.log" -c "$root/deploy/nginx/nginx.conf"
# The routing it promises, in the file nginx just accepted.
grep -q 'hash \$arg_volume consistent;' "$root/deploy/nginx/upstreams-local-3.conf"
grep -q 'proxy_set_header Upgrade \$http_upgrade;' "$root/deploy/nginx/slabcast-routing.conf"
grep -q 'proxy_set_header Connection \$connection_upgrade;' "$root/deploy/nginx/slabcast-routing.conf"
