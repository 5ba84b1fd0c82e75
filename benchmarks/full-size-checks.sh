#!/usr/bin/env bash
# The full-size runs of what the test suite checks on a few frames (tests/*.cmake
# keeps every test within two minutes): the GPU backend against the CPU over a whole 36-frame
# slap shot, peak and release included (the tests: the first 10 frames of the rise), and
# `compare` over a shot that starts bent. Reports the numbers; nothing here is timed or bounded.
#   benchmarks/full-size-checks.sh [OUT_DIR]     (default /tmp/stickbend-full-size)
# About 3 minutes on the 2-core machine with lavapipe. Uses build/ (scripts/build.sh makes it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
exe="${STICKBEND_BUILD_DIR:-$root/build}/app/stickbend"
out="${1:-/tmp/stickbend-full-size}"
[[ -x "$exe" ]] || { echo "full-size-checks: no $exe; run scripts/build.sh first" >&2; exit 2; }
mkdir -p "$out"

echo "== demo --backend both on the whole 36-frame shot of the tests (seed 7)"
"$exe" demo --frames 36 --seed 7 --backend both --out "$out/demo36" | tee "$out/demo36.log"

echo "== compare on six frames around the peak (the first three start bent)"
rm -rf "$out/peak6"
"$exe" synth --frames 6 --samples 1 --out "$out/peak6" >/dev/null
status=0
"$exe" compare "$out/peak6" --frames 6 --json "$out/compare-peak6.json" || status=$?
echo "compare exit status $status (0: every row within tolerance, 2: some row is not)"
echo "wrote $out/demo36/backends.json, $out/compare-peak6.json"
