#!/usr/bin/env bash
# stickbend on a Slurm cluster: one `stickbend process` an array task, then one summary.
# scripts/slurm/submit.sh submits both; by hand:
#   sbatch --array=1-N process-array.sbatch SHOT_LIST OUT [process options...]
#   sbatch --dependency=afterany:JOBID process-array.sbatch --summary SHOT_LIST OUT
# SHOT_LIST: one shot directory a line (absolute paths: tasks run wherever Slurm puts them).
# Task K processes line K into OUT/NNNN-NAME (K as four digits, NAME the shot directory's
# name), the name `stickbend batch` gives it, so `batch --resume` and `summary` read these
# results too. A task whose result is complete does nothing; one that was cut off (time limit,
# preemption) is resumed. The summary lists every line, a shot that never ran as failed.
# The resources are what one shot was measured to need (README "Many shots"): one core (process
# keeps one busy), 160 MB peak, 0.76 s a frame; raise --time for shots over 2,000 frames.
# STICKBEND: the program (default: stickbend on PATH).
#SBATCH --job-name=stickbend
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:30:00
set -euo pipefail

stickbend=${STICKBEND:-stickbend}
result_name() {  # line number, shot directory
  printf '%04d-%s' "$1" "$(basename "$(realpath -m "$2")")"
}

if [ "${1:-}" = "--summary" ]; then
  list=$2 out=$3
  results=() line=0
  while IFS= read -r shot || [ -n "$shot" ]; do
    line=$((line + 1))
    results+=("$out/$(result_name "$line" "$shot")")
  done <"$list"
  exec "$stickbend" summary "${results[@]}" --out "$out"
fi

list=${1:?usage: process-array.sbatch SHOT_LIST OUT [process options...]}
out=${2:?usage: process-array.sbatch SHOT_LIST OUT [process options...]}
shift 2
task=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N, or set SLURM_ARRAY_TASK_ID}
shot=$(sed -n "${task}p" "$list")
if [ -z "$shot" ]; then
  echo "process-array: line $task of $list is empty or missing" >&2
  exit 1
fi
result="$out/$(result_name "$task" "$shot")"
if [ -f "$result/report.json" ] && grep -Eq '"complete": *true' "$result/report.json"; then
  echo "process-array: $result is complete already"
  exit 0
fi
mkdir -p "$out"
# --resume continues a result cut off earlier and starts a new one afresh.
exec "$stickbend" process "$shot" --out "$result" --resume "$@"
