#!/usr/bin/env bash
# The GL path on a real GPU, as one bounded command for a bare machine with an NVIDIA card: runs the
# programs of a bundle made by tests/gpu/make-bundle.sh (no build, no packages, no network there).
#
# Usage: tests/gpu/device-check.sh [BUNDLE_DIR]        (default: .gpu-bundle in the repo's root)
#
# Steps, each bounded by `timeout`, all within SLABCAST_CHECK_TOTAL_S (default 480) seconds:
#   env         the card (nvidia-smi), the NVIDIA EGL vendor, whether the programs load
#   gpu-tests   the gpu-label tests (GlDeviceTest: EGL device vs the float64 reference; 77 = skipped)
#   tables-gl   slabcast-render --bench-tables --backend gl --gl egl
#   tables-cpu  the same with --backend cpu (skipped, saying so, where this build refuses it)
#   auto        slabcast-render with no --backend: which backend the start-up probe picks (gl on a GPU)
#   accuracy    slabcast-accuracy-bench --gl egl on the phantom and the bundle's real DICOM data
#   tables-gl-1024, tables-cpu-1024  both tables again at 1024 x 1024 an eye (appended to their logs)
# Every step's output goes to stdout and to a file in $OUT (the device tool's folder; otherwise
# SLABCAST_CHECK_OUT, default /tmp/slabcast-gpu-check): at most 7 files. A summary table ends it.
# Exit 0 when no step failed, 1 when one did, 2 when the bundle is missing.
#
# Settings (environment): SLABCAST_CHECK_STEPS (comma list, default all eight), SLABCAST_CHECK_TOTAL_S,
# SLABCAST_CHECK_BENCH_SECONDS (per benchmark cell, default 1), SLABCAST_CHECK_ACCURACY_SIZE (pixels a
# side, default 512), SLABCAST_CHECK_LOADER (auto: the system's glibc loader, else the bundle's; system;
# bundle).
set -uo pipefail
export LC_ALL=C

repo=$(cd "$(dirname "$0")/../.." && pwd)
bundle=${1:-$repo/.gpu-bundle}
if [ ! -f "$bundle/bin/slabcast-render" ] || [ ! -f "$bundle/MANIFEST.txt" ]; then
    echo "device-check: no bundle at $bundle (make one with tests/gpu/make-bundle.sh BUILD_DIR $bundle)" >&2
    exit 2
fi
bundle=$(cd "$bundle" && pwd)
# In case a copy lost the modes (the programs, and the fallback loader, which is run directly).
for f in "$bundle"/bin/* "$bundle"/glibc/ld-linux-x86-64.so.2; do
    [ -x "$f" ] || chmod +x "$f" 2>/dev/null || echo "device-check: cannot make $f executable" >&2
done
steps=${SLABCAST_CHECK_STEPS:-env,gpu-tests,tables-gl,tables-cpu,auto,accuracy,tables-gl-1024,tables-cpu-1024}
total_s=${SLABCAST_CHECK_TOTAL_S:-480}
bench_seconds=${SLABCAST_CHECK_BENCH_SECONDS:-1}
accuracy_size=${SLABCAST_CHECK_ACCURACY_SIZE:-512}
outdir=${OUT:-${SLABCAST_CHECK_OUT:-/tmp/slabcast-gpu-check}}
mkdir -p "$outdir" || { echo "device-check: cannot make $outdir" >&2; exit 2; }
start=$SECONDS
exec > >(tee "$outdir/device-check.log") 2>&1
tee_pid=$!

names=() statuses=() times=() notes=()
record() {  # STEP STATUS SECONDS NOTE
    names+=("$1") statuses+=("$2") times+=("$3") notes+=("$4")
    echo "== $1: $2${4:+ ($4)}"
}
wanted() { [[ ",$steps," == *",$1,"* ]]; }
left() { echo $((total_s - (SECONDS - start))); }

# bounded BUDGET LOG CMD...: runs CMD with at most BUDGET seconds (less if the total is nearly spent),
# output to stdout and appended to LOG; sets rc (124: timed out), took, and no_time (1: not started).
bounded() {
    local budget=$1 log=$2
    shift 2
    local limit
    limit=$(($(left) - 15))
    [ "$budget" -lt "$limit" ] && limit=$budget
    no_time=0
    if [ "$limit" -lt 5 ]; then
        rc=124 took=0 no_time=1
        echo "(no time left for: $*)" | tee -a "$log"
        return
    fi
    echo "\$ $* (at most ${limit} s)" | tee -a "$log"
    local t0=$SECONDS
    if command -v timeout >/dev/null; then
        timeout -k 5 "$limit" "$@" 2>&1 | tee -a "$log"
        rc=${PIPESTATUS[0]}
    else
        "$@" > >(tee -a "$log") 2>&1 &
        local pid=$!
        (sleep "$limit" && kill "$pid" 2>/dev/null) &
        local watchdog=$!
        wait "$pid"
        rc=$?
        kill "$watchdog" 2>/dev/null
        [ "$rc" -eq 143 ] && rc=124
    fi
    took=$((SECONDS - t0))
    [ "$rc" -eq 137 ] && rc=124
    echo "(exit $rc after ${took} s)" | tee -a "$log"
}

echo "slabcast device check: $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(uname -n), $(uname -m), kernel $(uname -r)"
echo "bundle $bundle:"
sed 's/^/  /' "$bundle/MANIFEST.txt" | grep -v '^    '
echo "output in $outdir; steps $steps; at most $total_s s"

# ---- env: the card, the EGL vendor, the loader -------------------------------------------------
envlog=$outdir/env.log
: >"$envlog"
gpu_present=0 card="" t0=$SECONDS
smi=$(command -v nvidia-smi)
for f in /usr/local/nvidia/bin/nvidia-smi /usr/bin/nvidia-smi; do
    [ -z "$smi" ] && [ -x "$f" ] && smi=$f
done
if [ -n "$smi" ]; then
    bounded 20 "$envlog" "$smi" --query-gpu=name,driver_version,memory.total,compute_cap,clocks.sm,clocks.max.sm --format=csv
    card=$(timeout 20 "$smi" --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null | head -1)
    [ -n "$card" ] && gpu_present=1
else
    echo "nvidia-smi: not found" | tee -a "$envlog"
fi
ls /dev/nvidia0 >/dev/null 2>&1 && gpu_present=1
echo "card: ${card:-none found}; GPU device node: $([ -e /dev/nvidia0 ] && echo /dev/nvidia0 || echo none)" | tee -a "$envlog"

# glvnd finds EGL vendors through JSON files; NVIDIA's lives in /usr/share/glvnd/egl_vendor.d on a
# normal install and in /usr/local/nvidia/share/glvnd/egl_vendor.d on this workplace's GPU machines
# (the driver's read-only mount). Only NVIDIA's is named, so no software vendor can win.
libpath=$bundle/lib
vendor_note=""
if [ -n "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ]; then
    vendor_json=$__EGL_VENDOR_LIBRARY_FILENAMES
    vendor_note="__EGL_VENDOR_LIBRARY_FILENAMES given: $vendor_json"
else
    vendor_json=""
    for d in /usr/local/nvidia/share/glvnd/egl_vendor.d /usr/share/glvnd/egl_vendor.d /etc/glvnd/egl_vendor.d \
        /usr/local/share/glvnd/egl_vendor.d; do
        for f in "$d"/*nvidia*.json; do
            [ -f "$f" ] && { vendor_json=$f; break 2; }
        done
    done
    if [ -z "$vendor_json" ]; then
        vendor_json=$(timeout 15 find /usr/local/nvidia /usr/share /etc /opt /usr/lib -maxdepth 6 \
            -path '*egl_vendor.d/*nvidia*.json' 2>/dev/null | head -1)
    fi
    if [ -n "$vendor_json" ]; then
        export __EGL_VENDOR_LIBRARY_FILENAMES=$vendor_json
        vendor_note="NVIDIA EGL vendor $vendor_json"
    else
        vendor_note="no NVIDIA EGL vendor JSON found: glvnd searches its default folders"
    fi
fi
if [ -n "$vendor_json" ] && [ -f "${vendor_json%%:*}" ]; then
    sed 's/^/  /' "${vendor_json%%:*}" | tee -a "$envlog"
    vendor_lib=$(sed -n 's/.*"library_path" *: *"\([^"]*\)".*/\1/p' "${vendor_json%%:*}" | head -1)
    vendor_dir=""
    case $vendor_lib in
        /*) vendor_dir=$(dirname "$vendor_lib") ;;
        ?*)
            for d in /usr/local/nvidia/lib64 /usr/local/nvidia/lib /usr/lib/x86_64-linux-gnu /usr/lib64 \
                /usr/lib/x86_64-linux-gnu/nvidia/current /usr/lib; do
                [ -e "$d/$vendor_lib" ] && { vendor_dir=$d; break; }
            done
            if [ -z "$vendor_dir" ] && command -v ldconfig >/dev/null; then
                found=$(ldconfig -p 2>/dev/null | awk -v l="$vendor_lib" '$1 == l && /x86-64/ { print $NF; exit }')
                [ -n "$found" ] && vendor_dir=$(dirname "$found")
            fi
            if [ -z "$vendor_dir" ]; then
                found=$(timeout 15 find /usr /opt -maxdepth 6 -name "$vendor_lib" 2>/dev/null | head -1)
                [ -n "$found" ] && vendor_dir=$(dirname "$found")
            fi
            ;;
    esac
    if [ -n "$vendor_dir" ]; then
        # The driver's other libraries (libnvidia-eglcore, -glsi) sit beside it.
        libpath=$libpath:$vendor_dir
        vendor_note+="; $vendor_lib in $vendor_dir"
    else
        vendor_note+="; its library $vendor_lib not found"
    fi
fi
echo "EGL: $vendor_note" | tee -a "$envlog"
libpath=$libpath${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}

# The programs need glibc >= the bundle's glibc-needed; an older target runs them through the
# bundle's Debian loader and libc instead.
glibc_needed=$(cat "$bundle/glibc-needed" 2>/dev/null || echo "?")
glibc_here=$(getconf GNU_LIBC_VERSION 2>/dev/null | awk '{ print $2 }')
loader=${SLABCAST_CHECK_LOADER:-auto}
rc=1
if [ "$loader" != bundle ]; then
    runner=(env "LD_LIBRARY_PATH=$libpath")
    loader_note="system loader (glibc ${glibc_here:-unknown}, bundle needs $glibc_needed)"
    bounded 20 "$envlog" "${runner[@]}" "$bundle/bin/slabcast-render" --help >/dev/null
    [ "$rc" -ne 0 ] && echo "the programs do not start with the system loader (exit $rc)" | tee -a "$envlog"
fi
if [ "$rc" -ne 0 ] && [ "$loader" != system ]; then
    runner=("$bundle/glibc/ld-linux-x86-64.so.2" --library-path "$bundle/glibc:$libpath")
    loader_note="the bundle's Debian glibc loader (system glibc ${glibc_here:-unknown}; bundle needs $glibc_needed)"
    bounded 20 "$envlog" "${runner[@]}" "$bundle/bin/slabcast-render" --help >/dev/null
fi
env_rc=$rc
echo "loader: $loader_note" | tee -a "$envlog"
if command -v ldd >/dev/null; then
    for p in "$bundle"/bin/*; do
        missing=$(LD_LIBRARY_PATH=$libpath ldd "$p" 2>&1 | grep -E "not found|version .* not found")
        [ -n "$missing" ] && echo "ldd $(basename "$p"): $missing" | tee -a "$envlog"
    done
fi
if [ "$env_rc" -eq 0 ]; then
    record env PASS $((SECONDS - t0)) "${card:-no nvidia-smi card}; $loader_note"
else
    record env FAIL $((SECONDS - t0)) "slabcast-render --help does not run (exit $env_rc; env.log says why)"
    for step in gpu-tests tables-gl tables-cpu auto accuracy; do
        wanted "$step" && record "$step" SKIP 0 "not run: the programs do not start"
    done
fi
run() {  # BUDGET LOG PROGRAM ARGS...
    local budget=$1 log=$2 program=$3
    shift 3
    bounded "$budget" "$log" "${runner[@]}" "$bundle/bin/$program" "$@"
}
timed_out() { [ "$no_time" -eq 1 ] && echo "not run: the $total_s s total was spent" || echo "timed out"; }
# A skip on a machine with an NVIDIA GPU is a failure: the GPU should have been found.
skip_or_fail() { [ "$gpu_present" -eq 1 ] && echo FAIL || echo SKIP; }
gl_renderer=""

# ---- gpu-tests: the gpu label --------------------------------------------------------------------
if wanted gpu-tests && [ "$env_rc" -eq 0 ]; then
    log=$outdir/gpu-tests.log
    : >"$log"
    while IFS=$'\t' read -r name exe skip args; do
        [ -n "$name" ] || continue
        # shellcheck disable=SC2086  # args are ctest's, word-split as ctest would
        run 60 "$log" "$exe" $args
        line=$(grep -E '^gl-[a-z]+ \(' "$log" | tail -1)
        [ -n "$line" ] && gl_renderer=${line%% via *}
        if [ "$rc" -eq 0 ]; then
            record "$name" PASS "$took" "$line"
        elif [ "$rc" -eq "${skip:-77}" ]; then
            why=$(grep '^SKIP' "$log" | tail -1)
            record "$name" "$(skip_or_fail)" "$took" "exit $rc: ${why:-skipped}$([ "$gpu_present" -eq 1 ] && echo '; but this machine has an NVIDIA GPU')"
        elif [ "$rc" -eq 124 ]; then
            record "$name" FAIL "$took" "$(timed_out)"
        else
            record "$name" FAIL "$took" "exit $rc: $(grep -E 'FAIL' "$log" | tail -1)"
        fi
    done <"$bundle/tests.tsv"
fi

# ---- tables-gl, tables-cpu: the paper's tables per backend ---------------------------------------
tables() {  # STEP BACKEND BUDGET ARGS...
    local step=$1 backend=$2 budget=$3
    shift 3
    # The 1024 x 1024 tables append to the 512 ones' log (the device tool returns at most 8 files).
    local log=$outdir/${step%-1024}.log
    [[ $step == *-1024 ]] || : >"$log"
    run "$budget" "$log" slabcast-render --bench-tables --bench-seconds "$bench_seconds" --backend "$backend" "$@"
    local renderer
    renderer=$(sed -n 's/^volume .*; renderer //p' "$log" | tail -1)
    [ "$backend" = gl ] && [ -z "$gl_renderer" ] && gl_renderer=$renderer
    if [ "$rc" -eq 0 ]; then
        if [ "$gpu_present" -eq 1 ] && [ "$backend" = gl ] && ! grep -qi nvidia <<<"$renderer"; then
            record "$step" FAIL "$took" "rendered by $renderer, not the NVIDIA GPU"
        else
            record "$step" PASS "$took" "$renderer"
        fi
    elif [ "$rc" -eq 2 ] && grep -q -- '^slabcast-render:.*--backend' "$log"; then
        record "$step" SKIP "$took" "this slabcast-render refuses --backend $backend: $(grep -m1 -- '^slabcast-render:.*--backend' "$log")"
    elif [ "$rc" -eq 124 ]; then
        record "$step" FAIL "$took" "$(timed_out) (partial table in $step.log)"
    else
        record "$step" FAIL "$took" "exit $rc: $(grep -m1 'slabcast-render:' "$log")"
    fi
}
wanted tables-gl && [ "$env_rc" -eq 0 ] && tables tables-gl gl 100 --gl egl
wanted tables-cpu && [ "$env_rc" -eq 0 ] && tables tables-cpu cpu 110

# ---- auto: which backend --backend auto (the default) picks, and its probe's timings --------------
# Logged into tables-cpu.log (the device tool returns at most 8 files). On an NVIDIA machine the
# pick must be gl; elsewhere either is right.
if wanted auto && [ "$env_rc" -eq 0 ]; then
    log=$outdir/tables-cpu.log
    echo "---- auto" >>"$log"
    run 30 "$outdir/auto.tmp" slabcast-render --bench --bench-seconds 0.3 --bench-pairs 20
    cat "$outdir/auto.tmp" >>"$log"
    chose=$(grep -m1 -o 'auto: chose.*' "$outdir/auto.tmp" | cut -c1-300)
    rm -f "$outdir/auto.tmp"
    if [ "$rc" -ne 0 ]; then
        record auto FAIL "$took" "exit $rc: $(grep -m1 'slabcast-render:' "$log")"
    elif [ "$gpu_present" -eq 1 ] && ! grep -q 'auto: chose gl' <<<"$chose"; then
        record auto FAIL "$took" "on an NVIDIA machine auto did not pick gl: $chose"
    else
        record auto PASS "$took" "${chose:-no 'auto: chose' line}"
    fi
fi

# ---- accuracy: GL against the float64 reference --------------------------------------------------
if wanted accuracy && [ "$env_rc" -eq 0 ]; then
    log=$outdir/accuracy.log
    : >"$log"
    volumes=(--volume phantom)
    [ -f "$bundle/data/CT_small.dcm" ] && volumes+=(--volume "$bundle/data/CT_small.dcm")
    [ -d "$bundle/data/CT5N" ] && volumes+=(--volume "$bundle/data/CT5N")
    run 120 "$log" slabcast-accuracy-bench --gl egl --size "$accuracy_size" "${volumes[@]}"
    # The bar (issue 8): >= 99.9 % of pixels within one count at the lung and bone windows.
    rows=$(awk '$2 ~ /^(lung|bone|narrow)$/ && $7 ~ /%$/' "$log" | wc -l)
    over=$(awk '($2 == "lung" || $2 == "bone") && $7 ~ /%$/ { v = $7; sub(/%/, "", v); if (v + 0 > 0.1) n++ } END { print n + 0 }' "$log")
    worst=$(awk '$7 ~ /%$/ && $6 + 0 > m { m = $6 + 0 } END { print m + 0 }' "$log")
    renderer=$(sed -n 's/^# \(gl-[a-z]* (.*)\) vs reference.*/\1/p' "$log" | head -1)
    if [ "$rc" -eq 0 ] && [ "$over" -eq 0 ]; then
        record accuracy PASS "$took" "$rows rows, largest difference $worst counts, every lung/bone row within the 0.1 % bar; $renderer"
    elif [ "$rc" -eq 0 ]; then
        record accuracy FAIL "$took" "$over lung/bone rows over the 0.1 % bar (of $rows rows); $renderer"
    elif [ "$rc" -eq 124 ]; then
        record accuracy FAIL "$took" "$(timed_out) after $rows rows"
    else
        record accuracy FAIL "$took" "exit $rc: $(grep -m1 -E 'accuracy-bench:|# render' "$log")"
    fi
fi

# ---- tables-gl-1024, tables-cpu-1024: a reading room's viewport ------------------------------------
# Last, so that a short budget cuts these rather than the accuracy check. 1024 x 1024 an eye: 1024 x 1024 an eye, the same rows (straight and rotated, N = 1 to 45).
big='{"image": {"width": 1024, "height": 1024}}'
wanted tables-gl-1024 && [ "$env_rc" -eq 0 ] && tables tables-gl-1024 gl 90 --gl egl --view "$big"
wanted tables-cpu-1024 && [ "$env_rc" -eq 0 ] && tables tables-cpu-1024 cpu 90 --view "$big"

# ---- summary --------------------------------------------------------------------------------------
failed=0
for st in "${statuses[@]}"; do
    [ "$st" = FAIL ] && failed=1
done
{
    echo
    echo "slabcast device check summary ($((SECONDS - start)) s in all)"
    echo "card:        ${card:-none (no nvidia-smi)}"
    echo "GL renderer: ${gl_renderer:-not reached}"
    echo "EGL:         $vendor_note"
    printf '%-14s %-5s %5s  %s\n' step result secs note
    for i in "${!names[@]}"; do
        printf '%-14s %-5s %5s  %s\n' "${names[$i]}" "${statuses[$i]}" "${times[$i]}" "${notes[$i]}"
    done
    echo "logs: $outdir; exit $failed"
} | tee "$outdir/summary.txt"
exec >&- 2>&-
wait "$tee_pid" 2>/dev/null
exit $failed
