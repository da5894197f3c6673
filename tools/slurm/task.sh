#!/usr/bin/env bash
# One task of the array that tools/slurm/submit.sh submits: evaluates shard
# $SLURM_ARRAY_TASK_ID of a work folder with `epas-tuner batch`, one thread per CPU Slurm gave
# the task. Slurm runs a copy of this script, so it uses nothing beside it.
#
#   sbatch --array=0-N --cpus-per-task=C task.sh WORK BIN [PRESET]
set -euo pipefail
work=${1:?usage: task.sh WORK BIN [PRESET]}
bin=${2:?usage: task.sh WORK BIN [PRESET]}
preset=${3:-}
shard=$work/shard-$(printf '%04d' "${SLURM_ARRAY_TASK_ID:?not run as a Slurm array task}")

args=(batch --in "$shard.jsonl" --out "$shard.out.jsonl" --threads "${SLURM_CPUS_PER_TASK:-1}")
[ -z "$preset" ] || args+=(--preset "$preset")
echo "task $SLURM_ARRAY_TASK_ID on $(hostname): $bin ${args[*]}"
# batch appends each result as it finishes and skips the ids already there, so a requeued or
# resubmitted task resumes. Its exit status (2: some lines unreadable, listed in this log) is
# kept for the merge, which names the failed tasks.
status=0
"$bin" "${args[@]}" || status=$?
echo "$status" > "$shard.rc"
echo "task $SLURM_ARRAY_TASK_ID: batch exited $status"
exit "$status"
