#!/usr/bin/env bash
# A plain check of deploy/container/Containerfile.{cpu,gpu} (hadolint is not in Debian 12, and no
# container can be built or run on the development machines: see deploy/README.md). For each file:
# its stages (a build stage that runs deploy/install-deps.sh and builds with CMake, then a runtime
# stage), every COPY --from naming an earlier stage, every file COPY'd from the context existing in
# the repository, and the last stage running as a non-root user with a HEALTHCHECK on /healthz, the
# port exposed and slabcast-server as its entry point; the GPU file's NVIDIA settings and EGL vendor
# file. Then it runs the build stage's last step, deploy/container/stage-runtime.sh, on this
# machine's build (the same Debian 12): every program staged, runnable, and every runtime package
# one that Debian has. Usage: check-containerfiles.sh REPO_ROOT BUILD_DIR
set -uo pipefail
root=${1:?usage: check-containerfiles.sh REPO_ROOT BUILD_DIR}
build=${2:?usage: check-containerfiles.sh REPO_ROOT BUILD_DIR}
failures=0
pass() { echo "ok   $*"; }
fail() { echo "FAIL $*"; failures=$((failures + 1)); }
expect() { local what=$1; shift; if "$@"; then pass "$what"; else fail "$what"; fi; }

# Joins continued lines (trailing backslash) so that each instruction is one line; drops comments.
instructions() { sed -e 's/[[:space:]]*$//' "$1" | grep -v '^[[:space:]]*#' | sed -e ':a' -e '/\\$/N; s/\\\n//; ta'; }

check_file() {
  local file=$1 gpu=$2 name
  name=$(basename "$file")
  local text
  text=$(instructions "$file")
  mapfile -t stages < <(grep -iE '^FROM ' <<<"$text" | awk '{for (i = 1; i <= NF; i++) if (toupper($i) == "AS") print $(i + 1)}')
  expect "$name: two named stages (${stages[*]})" test "${#stages[@]}" -ge 2
  expect "$name: the first stage is 'build'" test "${stages[0]:-}" = build
  # The build stage: from its FROM to the next FROM.
  local buildStage lastStage
  buildStage=$(awk 'toupper($1) == "FROM" {n++} n == 1' <<<"$text")
  lastStage=$(awk -v last="$(grep -ciE '^FROM ' <<<"$text")" 'toupper($1) == "FROM" {n++} n == last' <<<"$text")
  expect "$name: the build stage runs deploy/install-deps.sh" grep -qE '^RUN .*deploy/install-deps\.sh' <<<"$buildStage"
  expect "$name: the build stage builds with CMake" grep -qE '^RUN .*cmake --build' <<<"$buildStage"
  expect "$name: the build stage stages the runtime (stage-runtime.sh)" grep -qE 'deploy/container/stage-runtime\.sh' <<<"$buildStage"
  # COPY --from must name an earlier stage.
  local seen="" line
  while IFS= read -r line; do
    if grep -qiE '^FROM ' <<<"$line"; then
      seen="$seen $(awk '{for (i = 1; i <= NF; i++) if (toupper($i) == "AS") print $(i + 1)}' <<<"$line")"
    elif [[ $line =~ ^COPY[[:space:]]+--from=([^[:space:]]+) ]]; then
      local from=${BASH_REMATCH[1]}
      expect "$name: COPY --from=$from names an earlier stage" grep -qw -- "$from" <<<"$seen"
    elif [[ $line =~ ^COPY[[:space:]]+([^-][^[:space:]]*)[[:space:]] ]]; then
      local src=${BASH_REMATCH[1]}
      expect "$name: COPY $src exists in the repository" test -e "$root/$src"
    fi
  done <<<"$text"
  # The runtime stage.
  local user
  user=$(grep -E '^USER ' <<<"$lastStage" | tail -n1 | awk '{print $2}')
  expect "$name: runs as a non-root user ($user)" bash -c "[ -n '$user' ] && [ '${user%%:*}' != root ] && [ '${user%%:*}' != 0 ]"
  expect "$name: HEALTHCHECK on /healthz" grep -qE '^HEALTHCHECK .*CMD .*/healthz' <<<"$lastStage"
  expect "$name: exposes 8765" grep -qE '^EXPOSE 8765' <<<"$lastStage"
  expect "$name: the entry point is slabcast-server" grep -qE '^ENTRYPOINT \["/usr/local/bin/slabcast-server"\]' <<<"$lastStage"
  expect "$name: the default command reads the configuration file" grep -qE '^CMD \["--config", "/etc/slabcast/slabcast.conf"\]' <<<"$lastStage"
  expect "$name: the runtime stage installs stage-runtime.sh's package list" grep -q 'runtime-packages.txt' <<<"$lastStage"
  if [ "$gpu" = yes ]; then
    expect "$name: NVIDIA_DRIVER_CAPABILITIES=graphics,compute,utility" grep -qE 'NVIDIA_DRIVER_CAPABILITIES=graphics,compute,utility' <<<"$lastStage"
    expect "$name: glvnd (libegl1) installed" grep -qE 'apt-get install .*libegl1' <<<"$lastStage"
    expect "$name: the NVIDIA EGL vendor file goes to glvnd's folder" \
      grep -qE '^COPY deploy/container/10_nvidia.json /usr/share/glvnd/egl_vendor.d/' <<<"$lastStage"
    expect "$name: the vendor file names libEGL_nvidia.so.0 as its ICD" \
      grep -qE '"library_path"[[:space:]]*:[[:space:]]*"libEGL_nvidia\.so\.0"' "$root/deploy/container/10_nvidia.json"
  fi
}

check_file "$root/deploy/container/Containerfile.cpu" no
check_file "$root/deploy/container/Containerfile.gpu" yes

# The staging step, for real, on this machine's build.
if [ ! -x "$build/server/app-render/slabcast-render" ] || [ ! -x "$build/server/app-server/slabcast-server" ] ||
   [ ! -x "$build/client/load/slabcast-load" ]; then
  fail "the build in $build lacks slabcast-server, slabcast-render or slabcast-load"
else
  stage=$(mktemp -d)
  trap 'rm -rf "$stage"' EXIT
  if "$root/deploy/container/stage-runtime.sh" "$build" "$stage"; then
    pass "stage-runtime.sh ran on this build"
    for p in slabcast-server slabcast-render slabcast-load; do
      expect "staged $p runs (--help)" bash -c "'$stage/usr/local/bin/$p' --help >/dev/null"
    done
    expect "staged slabcast-dicom-reader beside the server (the server reads DICOM through it)" \
      test -x "$stage/usr/local/bin/slabcast-dicom-reader"
    expect "staged the image's configuration" test -s "$stage/etc/slabcast/slabcast.conf"
    list=$stage/usr/share/slabcast/runtime-packages.txt
    expect "the runtime package list is not empty ($(wc -l < "$list") packages)" test -s "$list"
    missing=$(while read -r p; do dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q 'install ok installed' || echo "$p"; done < "$list")
    expect "every runtime package is a Debian package installed here${missing:+ (not: $missing)}" test -z "$missing"
    for p in libwebsockets17 libgdcm3.0 libegl1 libegl-mesa0 libgl1-mesa-dri curl; do
      expect "the runtime packages include $p" grep -qx "$p" "$list"
    done
    if ! grep -q -- '-dev$' "$list"; then pass "no -dev package in the runtime"; else fail "a -dev package in the runtime: $(grep -- '-dev$' "$list" | tr '\n' ' ')"; fi
  else
    fail "stage-runtime.sh failed on this build"
  fi
fi

if command -v hadolint >/dev/null; then
  expect "hadolint Containerfile.cpu" hadolint "$root/deploy/container/Containerfile.cpu"
  expect "hadolint Containerfile.gpu" hadolint "$root/deploy/container/Containerfile.gpu"
fi
echo "containerfile checks: $failures failed"
[ "$failures" -eq 0 ]
