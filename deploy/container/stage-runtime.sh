#!/usr/bin/env bash
# Lays out what a runtime image needs from a build, under STAGE_DIR (copied to / by the image's last
# stage): the programs in /usr/local/bin, the browser client in /usr/share/slabcast/web, the image's
# configuration in /etc/slabcast/slabcast.conf, and in /usr/share/slabcast/runtime-packages.txt the
# Debian packages to install there: those that own each shared library the programs link (readelf,
# ldd, then dpkg -S, so the list follows the build instead of being kept by hand), plus what is
# loaded at run time rather than linked (Mesa's EGL vendor library and drivers) and curl for the
# HEALTHCHECK.
# Usage: deploy/container/stage-runtime.sh BUILD_DIR STAGE_DIR   (on the machine that built it)
set -euo pipefail
build=${1:?usage: stage-runtime.sh BUILD_DIR STAGE_DIR}
stage=${2:?usage: stage-runtime.sh BUILD_DIR STAGE_DIR}
here=$(cd "$(dirname "$0")" && pwd)
# slabcast-dicom-reader reads DICOM (GDCM) in a child process of the server, found beside it.
programs=(server/app-server/slabcast-server server/volume/slabcast-dicom-reader server/app-render/slabcast-render client/load/slabcast-load)

mkdir -p "$stage/usr/local/bin" "$stage/usr/share/slabcast" "$stage/etc/slabcast"
for p in "${programs[@]}"; do
  install -m 0755 "$build/$p" "$stage/usr/local/bin/"
done
if [ -d "$build/web" ]; then
  mkdir -p "$stage/usr/share/slabcast/web"
  cp -r "$build/web/." "$stage/usr/share/slabcast/web/"
fi
install -m 0644 "$here/slabcast.conf" "$stage/etc/slabcast/slabcast.conf"

# The libraries each program links directly (readelf's NEEDED; apt brings their own dependencies),
# at the paths ldd resolves them to, and the packages that own them, in one dpkg -S call. /lib and
# /usr/lib are one folder on Debian 12 (merged /usr), and dpkg knows each file under one of the two
# names, so both are asked.
needed=$(for p in "${programs[@]}"; do readelf -d "$build/$p" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'; done | sort -u)
resolved=$(for p in "${programs[@]}"; do ldd "$build/$p"; done | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}' | sort -u)
paths=()
for name in $needed; do
  path=$(awk -v n="$name" '$1 == n {print $2; exit}' <<<"$resolved")
  if [ -z "$path" ]; then
    echo "stage-runtime: ldd does not resolve $name" >&2
    exit 1
  fi
  real=$(readlink -f "$path")
  for candidate in "$path" "$real"; do
    paths+=("$candidate" "${candidate/#\/lib\//\/usr\/lib\/}" "${candidate/#\/usr\/lib\//\/lib\/}")
  done
done
# (dpkg -S exits 1 when some of the names are unknown to it, as half of them are.)
owners=$({ dpkg -S "${paths[@]}" 2>/dev/null || true; } | sed -n 's/^\([^:]*\)\(:[^:]*\)\?: \(\/.*\)$/\1 \3/p')
packages=()
for name in $needed; do
  path=$(awk -v n="$name" '$1 == n {print $2; exit}' <<<"$resolved")
  real=$(readlink -f "$path")
  owner=$(awk -v a="$path" -v b="$real" -v c="${path/#\/lib\//\/usr\/lib\/}" -v d="${real/#\/lib\//\/usr\/lib\/}" \
              -v e="${path/#\/usr\/lib\//\/lib\/}" -v f="${real/#\/usr\/lib\//\/lib\/}" \
              '$2 == a || $2 == b || $2 == c || $2 == d || $2 == e || $2 == f {print $1; exit}' <<<"$owners")
  if [ -z "$owner" ]; then
    echo "stage-runtime: no Debian package owns $name ($path)" >&2
    exit 1
  fi
  packages+=("$owner")
done
# Loaded at run time: glvnd's EGL finds Mesa through its vendor file (libegl-mesa0), which loads the
# DRI drivers (llvmpipe, and the GPUs' own for Mesa drivers); curl for the HEALTHCHECK.
packages+=(libegl-mesa0 libgl1-mesa-dri curl ca-certificates)
printf '%s\n' "${packages[@]}" | sort -u > "$stage/usr/share/slabcast/runtime-packages.txt"
echo "stage-runtime: ${#programs[@]} programs, $(wc -l < "$stage/usr/share/slabcast/runtime-packages.txt") packages -> $stage"
