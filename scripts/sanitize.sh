#!/usr/bin/env bash
# The sanitizer build (clang, ASan + UBSan, into build-fuzz/), run by scripts/test.sh after the
# suite: first the CPU unit tests of the areas that read users' files (geometry, shot format,
# calibration, import, acquisition, template), then the fuzz targets of the readers (shot.json,
# frames.csv, calibration.yml, PLY, OBJ, STL, labels.json) from their corpora in fuzz/corpus/,
# each for FUZZ_RUNS inputs (default 8000, seed 1) or FUZZ_SECONDS (default 60), whichever comes
# first (runs still differ a little: libFuzzer's seed does not fix everything). A sanitizer report,
# a leak, a crash, a hang or an uncaught exception fails the run; a fuzzer's input is kept in
# build-fuzz/found/ (add it to the target's corpus: it then runs in ctest as a regression test).
# Longer hunts: FUZZ_RUNS=-1 FUZZ_SECONDS=600 scripts/sanitize.sh fuzz_mesh_ply
#   scripts/sanitize.sh [FUZZ_TARGET...]     (with targets named: only those fuzzers, no unit tests)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${STICKBEND_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${FUZZ_SECONDS:-60}"
runs="${FUZZ_RUNS:-8000}"
# A failed malloc returns null as it does without ASan, so the reader sees what it sees in use.
export ASAN_OPTIONS="allocator_may_return_null=1:${ASAN_OPTIONS:-}"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g"
mkdir -p "$build_dir"
CC=clang CXX=clang++ cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTICKBEND_FUZZ=ON \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" >"$build_dir/configure.log" 2>&1 ||
  { cat "$build_dir/configure.log" >&2; exit 1; }
unit_tests=(geometry_tests shot_format_tests capture_calibration_tests capture_import_tests capture_acquisition_tests
            template_tests)
targets=("$@")
failed=0
# fuzz_calibration runs only when named: OpenCV 4.6's YAML parser (cv::FileStorage) loops forever
# on some damaged files; two such inputs are guarded against and kept in its corpus, but the
# fuzzer goes on finding others (a third in CI), so in the default run it would fail on luck.
# Its corpus is still replayed by ctest (FuzzCorpus.fuzz_calibration).
if [[ ${#targets[@]} -eq 0 ]]; then
  mapfile -t targets < <(ls "$root/fuzz/corpus" | grep -v '^fuzz_calibration$')
  cmake --build "$build_dir" -j "$(nproc)" --target fuzz_targets "${unit_tests[@]}"
  for t in "${unit_tests[@]}"; do
    echo "== $t under ASan + UBSan"
    if ! (cd "$build_dir/tests" && "./$t" --gtest_brief=1) >"$build_dir/$t.log" 2>&1; then
      echo "sanitize: $t failed, the log in $build_dir/$t.log:" >&2
      grep -m1 -A20 "ERROR: \|runtime error\|FAILED" "$build_dir/$t.log" >&2 || tail -30 "$build_dir/$t.log" >&2
      failed=$((failed + 1))
    else
      grep -E "PASSED|tests from" "$build_dir/$t.log" | tail -2 | tr '\n' ' '
      echo
    fi
  done
else
  cmake --build "$build_dir" -j "$(nproc)" --target fuzz_targets
fi
found="$build_dir/found"
mkdir -p "$found"
for t in "${targets[@]}"; do
  corpus="$(mktemp -d)"  # new inputs go here, not into the repository
  cp "$root/fuzz/corpus/$t/"* "$corpus/"
  echo "== fuzzer $t: $runs inputs or $seconds s"
  if ! "$build_dir/fuzz/$t" "$corpus" -seed=1 -runs="$runs" -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$found/$t-" -print_final_stats=1 >"$build_dir/$t.log" 2>&1; then
    echo "sanitize: fuzzer $t failed; its input is in $found, the log in $build_dir/$t.log:" >&2
    grep -m1 -A12 "ERROR\|==ERROR\|uncaught\|runtime error" "$build_dir/$t.log" >&2 || tail -20 "$build_dir/$t.log" >&2
    failed=$((failed + 1))
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$build_dir/$t.log" | tr '\n' ' '
    echo
  fi
  rm -rf "$corpus"
done
total=$(( ${#targets[@]} + ($# == 0 ? ${#unit_tests[@]} : 0) ))
echo "sanitize: unit test programs under ASan + UBSan, and fuzzers:"
echo "sanitize: $((total - failed)) passed, $failed failed"
[[ $failed -eq 0 ]]
