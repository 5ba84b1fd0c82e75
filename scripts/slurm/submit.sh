#!/usr/bin/env bash
# Submits a shot list to Slurm: a job array, one task a shot (process-array.sbatch), and the
# summary once every task has ended, failed ones included.
#   scripts/slurm/submit.sh SHOT_LIST OUT [process options, e.g. --procedural]
# Slurm's own logs go to OUT/logs/. Prints the two job ids.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
list=${1:?usage: submit.sh SHOT_LIST OUT [process options...]}
out=${2:?usage: submit.sh SHOT_LIST OUT [process options...]}
shift 2
shots=$(grep -c '' "$list")
if [ "$shots" -eq 0 ]; then
  echo "submit.sh: $list lists no shot" >&2
  exit 1
fi
mkdir -p "$out/logs"
array=$(sbatch --parsable --array="1-$shots" --output="$out/logs/slurm-%A_%a.log" \
  "$here/process-array.sbatch" "$list" "$out" "$@")
summary=$(sbatch --parsable --dependency="afterany:$array" --output="$out/logs/slurm-summary-%j.log" \
  "$here/process-array.sbatch" --summary "$list" "$out")
echo "submitted: array $array ($shots shots), summary $summary"
