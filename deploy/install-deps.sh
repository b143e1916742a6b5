#!/usr/bin/env bash
# Installs exactly what slabcast needs to build, test and run on Debian 12, from Debian's packages.
# Idempotent: packages already present are left alone, and apt-get update runs only when something is
# missing. Usage: sudo deploy/install-deps.sh   (root needed; CI runs it as root)
set -euo pipefail

packages=(
  # build
  build-essential cmake pkg-config ca-certificates
  # rendering: EGL (GPU or Mesa surfaceless llvmpipe), OSMesa fallback, GLM
  libegl-dev libegl-mesa0 libgl1-mesa-dri libosmesa6-dev libopengl-dev libgles-dev libglm-dev
  # volumes: DICOM, NIfTI, NRRD, gzip
  libgdcm-dev libnifti2-dev libteem-dev zlib1g-dev
  # images, protocol, server
  libopenimageio-dev openimageio-tools nlohmann-json3-dev libwebsockets-dev libzstd-dev
  # the h264 interactive stream: x264 encodes (server), libavcodec decodes (clients, tests)
  libx264-dev libavcodec-dev libavutil-dev
  # slabcast-bench video's VP9 rows: libvpx encodes (bench only), libavcodec decodes
  libvpx-dev
  # access: catalogue ids are short SHA-256 digests of the source (OpenSSL, which lws uses for TLS)
  libssl-dev
  # command lines and logs
  libcli11-dev libspdlog-dev
  # the format check (ctest FormatCheck)
  clang-format-14
  # the fuzz targets (tests/ci/fuzz.sh: clang-14, libFuzzer, the sanitizer runtimes) and the soak's
  # plot (slabcast-load --soak-plot)
  clang-14 libfuzzer-14-dev libclang-rt-14-dev gnuplot-nox
  # the CPU renderer: thread pool and portable SIMD with runtime dispatch
  libtbb-dev libhwy-dev
  # tests and benchmarks; JPEG-LS (CharLS) for slabcast-bench encode's lossless candidates
  libgtest-dev libgmock-dev libbenchmark-dev libcharls-dev
  # slabcast-bench draws its plots with gnuplot
  gnuplot-nox
  # clients: slabcast-view's window (GLFW, DejaVu for its overlay text); their e2e tests (Chromium for
  # the browser client, Xvfb and xdotool for the viewer's window)
  libglfw3-dev fonts-dejavu-core chromium xvfb xauth xdotool
  # deploy: routing by volume in front of several servers (tests/deploy NginxRoutingTest)
  nginx-light
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages (${missing[*]}); run as root" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y --no-install-recommends "${missing[@]}"
