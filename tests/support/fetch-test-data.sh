#!/usr/bin/env bash
# Fetches the real DICOM files the loader tests read, from Debian's python3-pydicom package (its
# bundled test files, MIT-licensed, anonymised). Nothing here is committed: tests/data is gitignored.
#
# Usage: tests/support/fetch-test-data.sh DIR        (e.g. tests/data)
#
# Layout afterwards:
#   DIR/pydicom/test_files/CT_small.dcm                    one 128 x 128 CT slice
#   DIR/pydicom/test_files/dicomdirtests/98892001/CT5N/    5 CT slices, file names not in slice order
#   DIR/pydicom/test_files/dicomdirtests/77654033/CT2/     CT slices with an irregular gap
#   DIR/pydicom/VERSION                                    the package version the files came from
#
# Idempotent: when DIR/pydicom/VERSION exists nothing is done. Needs apt-get (Debian 12); runs
# `apt-get update` once, only when the first download fails (that part needs root, as in CI).
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 DIR" >&2
  exit 2
fi
mkdir -p "$1" || { echo "fetch-test-data: cannot create $1" >&2; exit 1; }
dir=$(cd "$1" && pwd)
target=$dir/pydicom

if [ -f "$target/VERSION" ] && [ -f "$target/test_files/CT_small.dcm" ]; then
  echo "fetch-test-data: $target already present ($(cat "$target/VERSION"))"
  exit 0
fi

fail() {
  echo "fetch-test-data: $*" >&2
  exit 1
}

command -v apt-get >/dev/null || fail "apt-get not found: this script needs Debian (or fetch python3-pydicom by hand)"
command -v dpkg >/dev/null || fail "dpkg not found"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"

# apt-get download fetches as the _apt user when run as root: the temp dir must be writable by it.
chmod 0777 "$work"
if ! apt-get download python3-pydicom >/dev/null 2>"$work/download.log"; then
  echo "fetch-test-data: first download failed, running apt-get update" >&2
  apt-get update -qq || fail "apt-get update failed (need root and network to the Debian mirror)"
  apt-get download python3-pydicom 2>"$work/download.log" ||
    fail "apt-get download python3-pydicom failed: $(tail -n 3 "$work/download.log")"
fi

deb=$(ls "$work"/python3-pydicom_*.deb 2>/dev/null | head -n 1)
[ -n "$deb" ] || fail "no python3-pydicom .deb after apt-get download"
dpkg -x "$deb" "$work/x" || fail "dpkg -x $deb failed"

src=$(find "$work/x" -type d -path '*/pydicom/data/test_files' | head -n 1)
[ -n "$src" ] || fail "no pydicom/data/test_files folder in $deb"
[ -f "$src/CT_small.dcm" ] || fail "$deb has no CT_small.dcm"

# Copy into a temporary sibling first, then rename, so an interrupted run never leaves half a tree
# that the idempotence check above would accept.
rm -rf "$target.partial"
mkdir -p "$target.partial"
cp -r "$src" "$target.partial/test_files"
dpkg-deb -f "$deb" Version >"$target.partial/VERSION"
rm -rf "$target"
mv "$target.partial" "$target"
echo "fetch-test-data: $target from python3-pydicom $(cat "$target/VERSION")"
