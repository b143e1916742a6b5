#!/usr/bin/env bash
# Packs what tests/gpu/device-check.sh runs on a bare GPU machine: the programs, every shared library
# they load (stripped copies, found with ldd), libglvnd's EGL/OpenGL loaders, and the real DICOM test
# files when the source tree has them. Run it here, on the Debian machine that built BUILD_DIR.
#
# Usage: tests/gpu/make-bundle.sh BUILD_DIR OUT_DIR [--data DIR] [--max-mib N]
#   BUILD_DIR  a finished build (slabcast-render, slabcast-accuracy-bench, the gpu-label tests)
#   OUT_DIR    made afresh (emptied if it is a bundle already); e.g. .gpu-bundle in the repo's root,
#              which .gitignore ignores and the device tool's `carry` takes along (tests/gpu/README.md)
#   --data     the test data folder (default: the source tree's tests/data, if present)
#   --max-mib  fail when the bundle is larger (default 56: the device tool carries 64 MiB in all,
#              the repository's own files included)
#
# Left out on purpose (MANIFEST.txt in the bundle lists what was done):
#   - glibc (ld-linux, libc, libm, libmvec, libpthread, libdl, librt, libresolv, libutil, libanl, nss):
#     the target's own loader must load its own libc, and NVIDIA's EGL driver there links against it.
#     Debian 12's copies go to OUT_DIR/glibc/, used only when the target's glibc is older than the
#     bundle needs (device-check.sh then starts each program through that loader).
#   - Mesa (libEGL_mesa, the DRI drivers, libLLVM): on the GPU machine the NVIDIA EGL vendor renders.
#   - OpenImageIO (over 300 MiB with its dependencies) and OSMesa (needs libLLVM, ~100 MiB): the
#     programs link them but the checks never write an image or use OSMesa, so each is replaced by a
#     stub library with the same soname that defines exactly the symbols the programs import. An
#     OSMesa stub function returns 0 (no context: the factory reports OSMesa as failed); an
#     OpenImageIO stub function prints which function was called and exits 70.
set -euo pipefail
export LC_ALL=C

usage() {
    echo "usage: $0 BUILD_DIR OUT_DIR [--data DIR] [--max-mib N]" >&2
    exit 2
}
fail() {
    echo "make-bundle: $*" >&2
    exit 1
}
[ $# -ge 2 ] || usage
build=$(cd "$1" 2>/dev/null && pwd) || fail "no build folder $1"
out=$2
shift 2
data=""
max_mib=56
while [ $# -gt 0 ]; do
    case $1 in
        --data) [ $# -ge 2 ] || usage; data=$2; shift 2 ;;
        --max-mib) [ $# -ge 2 ] || usage; max_mib=$2; shift 2 ;;
        *) usage ;;
    esac
done
for tool in ldd readelf objdump strip gcc; do
    command -v "$tool" >/dev/null || fail "$tool not found (Debian: binutils, gcc, libc-bin)"
done

source_dir=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$build/CMakeCache.txt" 2>/dev/null || true)
[ -n "$source_dir" ] || source_dir=$(cd "$(dirname "$0")/../.." && pwd)
if [ -z "$data" ] && [ -d "$source_dir/tests/data" ]; then
    data=$source_dir/tests/data
fi

# The programs: the renderer, the accuracy bench, and every gpu-label test's executable (ctest
# knows them; names and arguments go to tests.tsv for device-check.sh).
programs=("$build/server/app-render/slabcast-render" "$build/tests/bench/slabcast-accuracy-bench")
tests_tsv=$(mktemp)
stub_work=$(mktemp -d)
trap 'rm -rf "$tests_tsv" "$stub_work"' EXIT
if command -v ctest >/dev/null && command -v jq >/dev/null; then
    # name, executable, skip code, arguments
    (cd "$build" && ctest --show-only=json-v1 -L gpu) |
        jq -r '.tests[] | [.name, .command[0],
               ((.properties // []) | map(select(.name == "SKIP_RETURN_CODE")) | (.[0].value // 77)),
               (.command[1:] | join(" "))] | @tsv' >"$tests_tsv"
else
    echo "make-bundle: ctest or jq missing; taking tests/render/GlDeviceTest as the only gpu test" >&2
    printf 'GlDeviceTest\t%s\t77\t\n' "$build/tests/render/GlDeviceTest" >"$tests_tsv"
fi
while IFS=$'\t' read -r _ exe _ _; do
    programs+=("$exe")
done <"$tests_tsv"
for p in "${programs[@]}"; do
    [ -x "$p" ] || fail "$p missing: build it first (cmake --build $build)"
done

if [ -e "$out" ]; then
    [ -f "$out/MANIFEST.txt" ] || [ -z "$(ls -A "$out")" ] ||
        fail "$out exists and is not a bundle: refusing to empty it"
    rm -rf "$out"
fi
mkdir -p "$out/bin" "$out/lib" "$out/glibc"
out=$(cd "$out" && pwd)
awk -F'\t' -v OFS='\t' '{ n = split($2, parts, "/"); $2 = parts[n]; print }' "$tests_tsv" >"$out/tests.tsv"

for p in "${programs[@]}"; do
    strip --strip-unneeded -o "$out/bin/$(basename "$p")" "$p"
done

is_glibc() {
    case $1 in
        ld-linux-x86-64.so.* | libc.so.* | libm.so.* | libmvec.so.* | libpthread.so.* | libdl.so.* | \
            librt.so.* | libresolv.so.* | libutil.so.* | libanl.so.* | libnsl.so.* | libnss_*.so.* | \
            libBrokenLocale.so.* | libthread_db.so.* | libc_malloc_debug.so.* | linux-vdso.so.*)
            return 0 ;;
    esac
    return 1
}

# Stubs first, so that ldd below resolves these sonames into the bundle and does not follow the real
# libraries' dependencies.
declare -A stub_mode=([libOpenImageIO.so.2.4]=fail [libOpenImageIO_Util.so.2.4]=fail [libOSMesa.so.8]=zero)
manifest_stubs=""
for p in "$out"/bin/*; do
    readelf -W --dyn-syms "$p" | awk '$7 == "UND" && $8 != "" { sub(/@.*/, "", $8); print $8 }'
done | sort -u >"$stub_work/undefined"
for soname in "${!stub_mode[@]}"; do
    real=""
    for p in "$out"/bin/*; do
        real=$(ldd "$p" | awk -v s="$soname" '$1 == s && $3 ~ /^\// { print $3; exit }')
        [ -n "$real" ] && break
    done
    [ -n "$real" ] || continue  # no program links it
    # type size name of each symbol the programs import from it
    readelf -W --dyn-syms "$real" |
        awk '$7 != "UND" && ($5 == "GLOBAL" || $5 == "WEAK") && $8 != "" { sub(/@.*/, "", $8); print $8, $4, $3 }' |
        sort -u -k1,1 | join - "$stub_work/undefined" >"$stub_work/$soname.syms" || true
    asm=$stub_work/$soname.s
    {
        echo "# stub for $soname ($real), generated by tests/gpu/make-bundle.sh"
        echo '.section .rodata'
        echo ".Llib: .asciz \"$soname\""
        echo '.text'
        echo '.globl slabcast_stub_called'
        echo '.hidden slabcast_stub_called'
        n=0
        while read -r name type size; do
            n=$((n + 1))
            case $type in
                FUNC | IFUNC | NOTYPE)
                    echo ".globl $name"
                    echo ".type $name, @function"
                    echo "$name:"
                    if [ "${stub_mode[$soname]}" = zero ]; then
                        echo '    xorl %eax, %eax'
                        echo '    ret'
                    else
                        echo '    leaq .Llib(%rip), %rdi'
                        echo "    leaq .Lname$n(%rip), %rsi"
                        echo '    jmp slabcast_stub_called'
                    fi
                    echo '.section .rodata'
                    echo ".Lname$n: .asciz \"$name\""
                    echo '.text'
                    ;;
                OBJECT)
                    echo '.data'
                    echo ".globl $name"
                    echo ".type $name, @object"
                    echo ".size $name, $((size > 0 ? size : 1))"
                    echo "$name: .zero $((size > 0 ? size : 1))"
                    echo '.text'
                    ;;
                *) fail "$soname: cannot stub $name (symbol type $type)" ;;
            esac
        done <"$stub_work/$soname.syms"
        echo '.section .note.GNU-stack,"",@progbits'
    } >"$asm"
    cat >"$stub_work/called.c" <<'EOF'
#include <stdio.h>
#include <unistd.h>
__attribute__((visibility("hidden"))) void slabcast_stub_called(const char* lib, const char* symbol) {
    fprintf(stderr, "slabcast GPU bundle: %s is a stub here (left out of the bundle for its size); %s was "
                    "called, so this program cannot do that from the bundle\n", lib, symbol);
    fflush(stderr);
    _exit(70);
}
EOF
    gcc -shared -fPIC -O1 -Wl,-soname,"$soname" -Wl,-z,noexecstack -o "$out/lib/$soname" \
        "$stub_work/called.c" "$asm"
    manifest_stubs+="stub $soname (${stub_mode[$soname]}; real one: $real), $(wc -l <"$stub_work/$soname.syms") symbols:"$'\n'
    manifest_stubs+="$(awk '{ print "  " $1 }' "$stub_work/$soname.syms" | c++filt)"$'\n'
done

# Every other library the programs load, and libglvnd's loaders (libOpenGL is not linked: GL entry
# points come from eglGetProcAddress, but it is glvnd's OpenGL library and costs little).
copy_lib() {  # SONAME REALPATH
    [ -e "$out/lib/$1" ] && return 0
    strip --strip-unneeded -o "$out/lib/$1" "$2"
}
for p in "$out"/bin/*; do
    while read -r soname arrow path _; do
        [ "$arrow" = "=>" ] || continue
        is_glibc "$soname" && continue
        [ "$path" = "not" ] && fail "$(basename "$p"): $soname not found here"
        copy_lib "$soname" "$path"
    done < <(LD_LIBRARY_PATH=$out/lib ldd "$p")
done
egl=$(ldd "$out/bin/slabcast-render" | awk '$1 == "libEGL.so.1" && $3 ~ /^\// { print $3; exit }')
[ -n "$egl" ] || fail "slabcast-render does not link libEGL.so.1"
libdir=$(dirname "$egl")
for soname in libEGL.so.1 libGLdispatch.so.0 libOpenGL.so.0; do
    [ -e "$libdir/$soname" ] || fail "$soname not found in $libdir (Debian: libegl1, libopengl0)"
    copy_lib "$soname" "$(readlink -f "$libdir/$soname")"
done
# libOpenGL's own needs (libGLdispatch) are in already; check nothing else is missing.
for l in "$out"/lib/*; do
    while read -r soname arrow path _; do
        [ "$arrow" = "=>" ] || continue
        is_glibc "$soname" && continue
        [ -e "$out/lib/$soname" ] || copy_lib "$soname" "$path"
    done < <(LD_LIBRARY_PATH=$out/lib ldd "$l")
done

# A stub must not shadow a real definition another bundled library or glibc makes.
for soname in "${!stub_mode[@]}"; do
    [ -f "$stub_work/$soname.syms" ] || continue
    for l in "$out"/lib/* /lib/x86_64-linux-gnu/libc.so.6 /lib/x86_64-linux-gnu/libm.so.6; do
        [ -n "${stub_mode[$(basename "$l")]:-}" ] && continue
        shadowed=$(readelf -W --dyn-syms "$l" |
            awk '$7 != "UND" && $8 != "" { sub(/@.*/, "", $8); print $8 }' | sort -u |
            join - <(awk '{ print $1 }' "$stub_work/$soname.syms") || true)
        [ -z "$shadowed" ] || fail "stub $soname would shadow $(basename "$l")'s: $shadowed"
    done
done

# Every program must load and bind (ldd -r relocates everything) from the bundle and glibc alone.
for p in "$out"/bin/*; do
    report=$(LD_LIBRARY_PATH=$out/lib ldd -r "$p" 2>&1)
    if grep -E "not found|undefined symbol" <<<"$report"; then
        fail "$(basename "$p") does not load from the bundle"
    fi
    while read -r soname arrow path _; do
        [ "$arrow" = "=>" ] || continue
        is_glibc "$soname" && continue
        case $path in "$out"/lib/*) ;; *) fail "$(basename "$p"): $soname resolves outside the bundle ($path)" ;; esac
    done <<<"$report"
done

# Debian 12's glibc, for a target whose own is older than the newest version the bundle asks for.
glibc_needed=$(objdump -T "$out"/bin/* "$out"/lib/* 2>/dev/null | grep -o 'GLIBC_[0-9][0-9.]*' | sort -u -V | tail -1)
for soname in ld-linux-x86-64.so.2 libc.so.6 libm.so.6 libmvec.so.1 libpthread.so.0 libdl.so.2 librt.so.1 libresolv.so.2; do
    cp "$(readlink -f "/lib/x86_64-linux-gnu/$soname")" "$out/glibc/$soname"
done
chmod +x "$out/glibc/ld-linux-x86-64.so.2"
echo "${glibc_needed#GLIBC_}" >"$out/glibc-needed"

# The real DICOM test files the accuracy bench reads (CT_small.dcm, the CT5N series).
data_note="no test data (give --data, or run tests/support/fetch-test-data.sh tests/data first)"
if [ -n "$data" ]; then
    files=$data/pydicom/test_files
    mkdir -p "$out/data"
    [ -f "$files/CT_small.dcm" ] && cp "$files/CT_small.dcm" "$out/data/"
    [ -d "$files/dicomdirtests/98892001/CT5N" ] && cp -r "$files/dicomdirtests/98892001/CT5N" "$out/data/"
    data_note="test data from $files: $(cd "$out/data" && echo *)"
    [ -n "$(ls -A "$out/data")" ] || { rmdir "$out/data"; data_note="no test data in $files"; }
fi

# Nothing but plain files (the device tool carries links as links).
links=$(find "$out" -type l)
[ -z "$links" ] || fail "links in the bundle: $links"
size_kib=$(du -sk "$out" | awk '{ print $1 }')
commit=$(git -C "$source_dir" rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git -C "$source_dir" status --porcelain --untracked-files=no 2>/dev/null | head -1)
{
    echo "slabcast GPU bundle, made $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(uname -n) ($(sed -n 's/^PRETTY_NAME=//p' /etc/os-release | tr -d '"'))"
    echo "source $source_dir at $commit${dirty:+ (with uncommitted changes)}; build $build"
    echo "size $((size_kib / 1024)) MiB ($size_kib KiB)"
    echo "glibc needed $glibc_needed; Debian's $(ldd --version | head -1 | awk '{ print $NF }') in glibc/ for older targets"
    echo "$data_note"
    echo "programs: $(cd "$out/bin" && echo *)"
    echo "gpu tests (tests.tsv): $(cut -f1 "$out/tests.tsv" | tr '\n' ' ')"
    echo "libraries: $(cd "$out/lib" && echo *)"
    printf '%s' "$manifest_stubs"
} >"$out/MANIFEST.txt"
cat "$out/MANIFEST.txt"
[ "$size_kib" -le $((max_mib * 1024)) ] || fail "the bundle is $((size_kib / 1024)) MiB, over --max-mib $max_mib"
