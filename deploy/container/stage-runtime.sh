#!/usr/bin/env bash
# Lays out what a runtime image needs from a build, under STAGE_DIR (copied to / by the image's last
# stage): the programs in /usr/local/bin, the browser client in /usr/share/slabcast/web, the image's
# configuration in /etc/slabcast/slabcast.conf, and in /usr/share/slabcast/runtime-packages.txt the
# Debian packages to install there: those that own each shared library the programs link (ldd, then
# dpkg -S, so the list follows the build instead of being kept by hand), plus what is loaded at run
# time rather than linked (Mesa's EGL vendor library and drivers) and curl for the HEALTHCHECK.
# Usage: deploy/container/stage-runtime.sh BUILD_DIR STAGE_DIR   (on the machine that built it)
set -euo pipefail
build=${1:?usage: stage-runtime.sh BUILD_DIR STAGE_DIR}
stage=${2:?usage: stage-runtime.sh BUILD_DIR STAGE_DIR}
here=$(cd "$(dirname "$0")" && pwd)
programs=(server/app-server/slabcast-server server/app/slabcast-render client/load/slabcast-load)

mkdir -p "$stage/usr/local/bin" "$stage/usr/share/slabcast" "$stage/etc/slabcast"
for p in "${programs[@]}"; do
  install -m 0755 "$build/$p" "$stage/usr/local/bin/"
done
if [ -d "$build/web" ]; then
  mkdir -p "$stage/usr/share/slabcast/web"
  cp -r "$build/web/." "$stage/usr/share/slabcast/web/"
fi
install -m 0644 "$here/slabcast.conf" "$stage/etc/slabcast/slabcast.conf"

# Shared libraries -> owning packages. ldd prints "name => /path (addr)"; /lib and /usr/lib are the
# same folder on Debian 12 (merged /usr), and dpkg knows a file under one of the two names.
libraries=$(for p in "${programs[@]}"; do ldd "$build/$p"; done | awk '$2 == "=>" && $3 ~ /^\// {print $3}' | sort -u)
packages=()
for lib in $libraries; do
  real=$(readlink -f "$lib")
  owner=""
  for candidate in "$lib" "$real" "${lib/#\/lib\//\/usr\/lib\/}" "${real/#\/lib\//\/usr\/lib\/}" \
                   "${lib/#\/usr\/lib\//\/lib\/}" "${real/#\/usr\/lib\//\/lib\/}"; do
    owner=$(dpkg -S "$candidate" 2>/dev/null | head -n1 | cut -d: -f1) && [ -n "$owner" ] && break
  done
  if [ -z "$owner" ]; then
    echo "stage-runtime: no Debian package owns $lib" >&2
    exit 1
  fi
  packages+=("$owner")
done
# Loaded at run time: glvnd's EGL finds Mesa through its vendor file (libegl-mesa0), which loads the
# DRI drivers (llvmpipe, and the GPUs' own for Mesa drivers); curl for the HEALTHCHECK.
packages+=(libegl-mesa0 libgl1-mesa-dri curl ca-certificates)
printf '%s\n' "${packages[@]}" | sort -u > "$stage/usr/share/slabcast/runtime-packages.txt"
echo "stage-runtime: ${#programs[@]} programs, $(wc -l < "$stage/usr/share/slabcast/runtime-packages.txt") packages -> $stage"
