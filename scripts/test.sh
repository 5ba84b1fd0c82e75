#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (ctest). GPU tests run on
# whatever Vulkan device is present; on a machine without a GPU that is lavapipe.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh"
build_dir="${STICKBEND_BUILD_DIR:-$root/build}"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" --timeout 120
