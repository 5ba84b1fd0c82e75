#!/usr/bin/env bash
# On a machine with a GPU: sets up the Vulkan loader if the machine lacks one, builds (unless
# STICKBEND_BUILD_DIR already holds a build), runs the GPU tests, `stickbend bench` on both
# backends and `stickbend compare`, and writes their JSON and logs to the given directory
# ($OUT by default). Sized to end within 8 minutes on a GPU machine after the build: each step
# has its own time limit, and a step that fails is logged without stopping the others.
#   scripts/gpu-bench.sh [OUT_DIR]
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-${OUT:-}}"
if [[ -z "$out" ]]; then
  echo "gpu-bench: give an output directory (or set OUT)" >&2
  exit 2
fi
mkdir -p "$out"
build_dir="${STICKBEND_BUILD_DIR:-$root/build-gpu}"

# A bare machine may have the NVIDIA driver but no Vulkan loader: unpack the loader packages
# carried in .gl/ (see the device notes), and point the loader at the driver's ICD file.
if ! ldconfig -p | grep -q libvulkan; then
  if compgen -G "$root/.gl/*.deb" >/dev/null; then
    for f in "$root"/.gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
  else
    echo "gpu-bench: no libvulkan on this machine and no loader packages in $root/.gl" >&2
  fi
fi
nvidia_icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [[ -z "${VK_DRIVER_FILES:-}" && -f "$nvidia_icd" ]]; then export VK_DRIVER_FILES="$nvidia_icd"; fi

if [[ ! -x "$build_dir/app/stickbend" ]]; then
  echo "== build ($build_dir)"
  cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$out/build.log" 2>&1 &&
    cmake --build "$build_dir" -j "$(nproc)" >>"$out/build.log" 2>&1 || {
    echo "gpu-bench: build failed, see $out/build.log" >&2
    tail -20 "$out/build.log" >&2
    exit 1
  }
fi
exe="$build_dir/app/stickbend"
status=0
"$exe" devices >"$out/devices.txt" 2>&1 || status=1
cat "$out/devices.txt"

echo "== GPU tests"
timeout 240 ctest --test-dir "$build_dir" -L gpu --output-on-failure -j "$(nproc)" --timeout 200 \
  --output-junit "$out/gpu-tests.xml" >"$out/gpu-tests.log" 2>&1 || status=1
tail -5 "$out/gpu-tests.log"

echo "== bench"
timeout 150 "$exe" bench --backend both --frames 16 --warmup 4 --json "$out/bench.json" 2>&1 | tee "$out/bench.log" ||
  status=1
echo "== compare"
timeout 90 "$exe" compare --frames 8 --json "$out/compare.json" 2>&1 | tee "$out/compare.log" || status=1
exit $status
