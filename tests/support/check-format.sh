#!/usr/bin/env bash
# Every tracked C++ file is clang-formatted (.clang-format; clang-format 14, Debian's clang-format-14),
# vendored code excepted: the check CI runs (ctest FormatCheck). Prints each file that differs and
# the command that fixes it. Usage: tests/support/check-format.sh [SOURCE_DIR]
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
files=()
while IFS= read -r -d '' file; do
  files+=("$root/$file")
done < <(git -C "$root" ls-files -z -- '*.cpp' '*.hpp' '*.h' ':!:*/vendor/*')
# One run over every file (a process a file costs more than the formatting); it names each file
# that differs, with the first difference.
if out=$("$format" --dry-run --Werror "${files[@]}" 2>&1); then
  echo "all ${#files[@]} tracked C++ files are clang-formatted ($format)"
  exit 0
fi
bad=$(sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: .*/\1/p' <<<"$out" | sort -u | sed "s|^$root/||" | tr '\n' ' ')
echo "not clang-formatted: $bad"
echo "fix: (cd $root && $format -i $bad)"
exit 1
