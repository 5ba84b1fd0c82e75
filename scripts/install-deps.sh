#!/usr/bin/env bash
# Installs every Debian 12 package that stickbend's build, tests and demo need.
# Idempotent: packages already present are skipped by apt. Runs as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  # Vulkan compute: loader, headers, lavapipe (CPU device), validation layers, shader compiler
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools glslang-tools spirv-tools
  # window and viewer
  libglfw3-dev libimgui-dev xvfb xauth
  # maths, geometry, registration
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libembree-dev libopen3d-dev libnanoflann-dev
  # images, stereo, cameras (Debian's libaravis-dev forgets libusb-1.0-0-dev, which its .pc needs)
  libopencv-dev libaravis-dev aravis-tools libusb-1.0-0-dev
  # the capture tests' second fake GigE camera needs 127.0.0.2 on lo (ip addr add)
  iproute2
  # meshing and the independent FEM reference
  tetgen calculix-ccx
  # command line, files, tests, benchmarks
  libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  # many shots on this machine (stickbend batch)
  parallel
  # the sanitizer build and the fuzzers (scripts/sanitize.sh): clang with libFuzzer, ASan, UBSan
  clang libclang-rt-14-dev
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
