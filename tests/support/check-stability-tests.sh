#!/usr/bin/env bash
# Every row of server/render/STABILITY.md's table names at least one test, and every test it names
# exists in the build: the table is a claim about the conformance suite, so a renamed or deleted test
# must fail here rather than leave a row that points at nothing. (ctest runs the tests themselves.)
#
# A name is `Suite.Test`; `Conformance` is short for RendererConformanceTest, as the file says. The
# suite's executable is the one in the build tree called Suite or SuiteTest, and the test must be in
# its --gtest_list_tests, with or without a parameterised instantiation's prefix ("Renderers/") and
# parameter ("/cpu").
# Usage: tests/support/check-stability-tests.sh STABILITY_MD BUILD_DIR   (ctest StabilityTableNamesTests)
set -euo pipefail
table="${1:?usage: check-stability-tests.sh STABILITY_MD BUILD_DIR}"
build="${2:?usage: check-stability-tests.sh STABILITY_MD BUILD_DIR}"
[ -f "$table" ] || { echo "check-stability-tests: no $table" >&2; exit 1; }

# The table's body rows: lines starting with '|' after the header and its |---| separator.
rows=$(awk '/^\|---/ { body = 1; next } body && /^\|/ { print }' "$table")
[ -n "$rows" ] || { echo "check-stability-tests: $table has no table rows" >&2; exit 1; }

failures=0
row_count=0
declare -A listing  # executable path -> its --gtest_list_tests, flattened to Suite.Test lines

# Flattens gtest's listing ("Prefix/Suite." then "  Test/param  # GetParam() = ...") to
# "Suite.Test" lines, with the instantiation prefix and the parameter dropped.
flat_listing() {
  "$1" --gtest_list_tests 2>/dev/null | awk '
    /^[^ ]/ { suite = $1; sub(/\.$/, "", suite); sub(/^.*\//, "", suite); next }
    /^  / { test = $1; sub(/\/.*$/, "", test); print suite "." test }' | sort -u
}

find_executable() {
  local name
  for name in "$1" "$1Test"; do
    local found
    found=$(find "$build/tests" -type f -name "$name" -perm -u+x 2>/dev/null | head -n 1)
    if [ -n "$found" ]; then
      echo "$found"
      return 0
    fi
  done
  return 1
}

while IFS= read -r row; do
  row_count=$((row_count + 1))
  extreme=$(echo "$row" | awk -F'|' '{ print $2 }' | sed 's/^ *//; s/ *$//')
  # The last column holds the names, each in backticks.
  tests_column=$(echo "$row" | awk -F'|' '{ print $(NF - 1) }')
  names=$(echo "$tests_column" | grep -oE '`[A-Za-z0-9_]+\.[A-Za-z0-9_]+`' | tr -d '`' || true)
  if [ -z "$names" ]; then
    echo "FAIL: the row \"$extreme\" names no test"
    failures=$((failures + 1))
    continue
  fi
  for name in $names; do
    suite=${name%%.*}
    test=${name#*.}
    [ "$suite" = Conformance ] && suite=RendererConformanceTest
    if ! exe=$(find_executable "$suite"); then
      echo "FAIL: the row \"$extreme\" names $name, but no executable $suite or ${suite}Test is built"
      failures=$((failures + 1))
      continue
    fi
    [ -n "${listing[$exe]+set}" ] || listing[$exe]=$(flat_listing "$exe")
    if ! grep -qxF "$suite.$test" <<<"${listing[$exe]}"; then
      echo "FAIL: the row \"$extreme\" names $name, which $(basename "$exe") does not have"
      failures=$((failures + 1))
    fi
  done
done <<<"$rows"

if [ "$failures" -ne 0 ]; then
  echo "check-stability-tests: $failures missing test names in the $row_count rows of $table"
  exit 1
fi
echo "check-stability-tests: each of the $row_count rows of $table names tests, and every one exists"
