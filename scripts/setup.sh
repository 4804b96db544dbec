#!/usr/bin/env bash
# Installs the Debian packages the project needs (only the missing ones), then configures and
# builds into build/ (binaries in build/bin/). Idempotent: a second run only rebuilds.
#   ./scripts/setup.sh              # install + configure + build
#   OMNI_BUILD_TYPE=Debug ./scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake ninja-build g++ pkg-config git
  libeigen3-dev libflatbuffers-dev flatbuffers-compiler zlib1g-dev
  libopencv-dev libgtest-dev libbenchmark-dev libyaml-cpp-dev libhdf5-dev
  nlohmann-json3-dev libcurl4-openssl-dev
  pybind11-dev python3-dev   # the Python package omni (runtime/python)
  libonnx-dev libprotobuf-dev protobuf-compiler libonnx-testdata
  python3-numpy python3-torch python3-torchvision python3-onnx python3-h5py python3-matplotlib
  # scripts/fuzz.sh and test.sh's ThreadSanitizer run: clang, libFuzzer, the sanitizer runtimes
  clang libclang-rt-14-dev
)

# The aarch64 (Jetson) cross build: cross compiler, qemu to run its tests, arm64 libraries.
# OMNI_SKIP_AARCH64=1 skips it.
if [ "${OMNI_SKIP_AARCH64:-0}" != 1 ] && [ "$(uname -m)" = x86_64 ]; then
  PACKAGES+=(crossbuild-essential-arm64 qemu-user libflatbuffers-dev:arm64 zlib1g-dev:arm64 libgtest-dev:arm64
            libstdc++6:arm64)
  if ! dpkg --print-foreign-architectures | grep -qx arm64; then
    if [ "$(id -u)" -ne 0 ]; then sudo dpkg --add-architecture arm64; else dpkg --add-architecture arm64; fi
  fi
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

BUILD_DIR=${OMNI_BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="${OMNI_BUILD_TYPE:-Release}" > /dev/null
echo "setup: building in $BUILD_DIR/ ..."
cmake --build "$BUILD_DIR" -j "$(nproc)"
