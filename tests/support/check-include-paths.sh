#!/usr/bin/env bash
# No translation unit of the build has a source root of the server's (server/, or the source tree
# itself) on its include path: each library exports its own public headers (cmake/ExportHeaders.cmake),
# so a dependency that is not linked fails to compile instead of compiling by accident. Reads the
# build's compile_commands.json; prints each offending file with the path it was given.
# Usage: tests/support/check-include-paths.sh SOURCE_DIR BUILD_DIR   (ctest IncludePathsCheck)
set -euo pipefail
src=$(realpath "${1:?usage: check-include-paths.sh SOURCE_DIR BUILD_DIR}")
db="${2:?usage: check-include-paths.sh SOURCE_DIR BUILD_DIR}/compile_commands.json"
[ -f "$db" ] || { echo "check-include-paths: no $db" >&2; exit 1; }
# The include options of each command: -I DIR, -IDIR, -isystem DIR, -iquote DIR.
bad=$(grep -oE '"(command|file)": "[^"]*"' "$db" | awk -v src="$src" '
  /^"command"/ {
    n = split($0, w, " ")
    cmd_bad = ""
    for (i = 1; i <= n; ++i) {
      dir = ""
      if (w[i] ~ /^-I./) dir = substr(w[i], 3)
      else if (w[i] == "-I" || w[i] == "-isystem" || w[i] == "-iquote") dir = w[i + 1]
      gsub(/"$/, "", dir)
      sub(/\/$/, "", dir)
      if (dir == src "/server" || dir == src) cmd_bad = dir
    }
    next
  }
  /^"file"/ && cmd_bad != "" { print substr($0, 10, length($0) - 10) ": " cmd_bad; cmd_bad = "" }')
if [ -n "$bad" ]; then
  echo "check-include-paths: these translation units have a source root on their include path:"
  echo "$bad"
  exit 1
fi
echo "check-include-paths: $(grep -c '"file"' "$db") translation units, none with $src/server or $src on its include path"
