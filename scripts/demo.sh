#!/usr/bin/env bash
# Installs what is missing, builds, and runs `stickbend demo` on the built-in synthetic shot.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh"
build_dir="${STICKBEND_BUILD_DIR:-$root/build}"
"$build_dir/app/stickbend" demo --out "${STICKBEND_DEMO_OUT:-$root/out/demo}"
