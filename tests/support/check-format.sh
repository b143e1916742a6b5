#!/usr/bin/env bash
# The C++ files a branch changed are clang-formatted (.clang-format; clang-format 14, Debian's
# clang-format-14), vendored code excepted: the check CI runs (ctest FormatCheck). On a branch, the
# files changed since its merge base with main (committed or not); on main itself, or in a clone
# without main's history (a shallow CI clone), every tracked C++ file. Prints each file that differs
# and the command that fixes it.
# Usage: tests/support/check-format.sh [SOURCE_DIR]; SLABCAST_FORMAT_BASE=REF compares with REF's
# merge base instead of main's.
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
format=$(command -v clang-format-14 || command -v clang-format || true)
if [ -z "$format" ]; then
  echo "SKIP: no clang-format-14 (apt-get install clang-format-14)"
  exit 77
fi
if ! git -C "$root" rev-parse --git-dir >/dev/null 2>&1; then
  echo "SKIP: $root is not a git checkout (the check lists tracked files)"
  exit 77
fi
cxx=('*.cpp' '*.hpp' '*.h' ':!:*/vendor/*')
base=
for ref in ${SLABCAST_FORMAT_BASE:-main origin/main}; do
  if base=$(git -C "$root" merge-base HEAD "$ref" 2>/dev/null); then
    break
  fi
done
head=$(git -C "$root" rev-parse HEAD)
files=()
if [ -n "$base" ] && [ "$base" != "$head" ]; then
  scope="changed since the merge base with $ref (${base:0:12})"
  while IFS= read -r -d '' file; do
    files+=("$root/$file")
  done < <(git -C "$root" diff -z --name-only --diff-filter=ACMR "$base" -- "${cxx[@]}"
           git -C "$root" ls-files -z --others --exclude-standard -- "${cxx[@]}")
else
  scope="tracked"
  while IFS= read -r -d '' file; do
    files+=("$root/$file")
  done < <(git -C "$root" ls-files -z -- "${cxx[@]}")
fi
if [ ${#files[@]} -eq 0 ]; then
  echo "no C++ files $scope"
  exit 0
fi
# One run over every file (a process a file costs more than the formatting); it names each file
# that differs, with the first difference.
if out=$("$format" --dry-run --Werror "${files[@]}" 2>&1); then
  echo "all ${#files[@]} C++ files $scope are clang-formatted ($format)"
  exit 0
fi
bad=$(sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: .*/\1/p' <<<"$out" | sort -u | sed "s|^$root/||" | tr '\n' ' ')
echo "not clang-formatted: $bad"
echo "fix: (cd $root && $format -i $bad)"
exit 1
