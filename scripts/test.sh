#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (ctest), then the sanitizer
# build (scripts/sanitize.sh: unit tests under ASan + UBSan, and the readers' fuzzers). GPU tests
# run on whatever Vulkan device is present; on a machine without a GPU that is lavapipe.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh"
build_dir="${STICKBEND_BUILD_DIR:-$root/build}"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" --timeout 120 | tee "$build_dir/ctest.log"
bash "$root/scripts/sanitize.sh"
# ctest's summary last, where CI reads how many tests ran.
grep -E "tests passed|tests failed" "$build_dir/ctest.log" | tail -1
