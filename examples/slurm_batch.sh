#!/usr/bin/env bash
# A part library as a Slurm job array without Ray: each array task analyses its shard of the
# library with the CLI (--shard K/N, the parts in path order, every N-th from K), writing its own
# rows; a last job joins them (merge keeps the first row of a part and reports duplicates).
#
#   sbatch --array=0-15 examples/slurm_batch.sh /shared/parts /shared/out
#   # when every task is done:
#   sensorless merge /shared/out/library.jsonl /shared/out/shard-*.jsonl
#
# A task that is killed (pre-emption, time limit) is resubmitted as is: --resume keeps the rows it
# finished, keyed by canonical path, file content and options. A Kubernetes Indexed Job runs the
# same script: its pods get JOB_COMPLETION_INDEX; set JOB_COMPLETIONS to the job's completions in
# the pod spec.
#SBATCH --job-name=sensorless
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
set -euo pipefail
parts=${1:?the part library}
out=${2:?the output folder}
index=${SLURM_ARRAY_TASK_ID:-${JOB_COMPLETION_INDEX:-0}}
count=${SLURM_ARRAY_TASK_COUNT:-${JOB_COMPLETIONS:-1}}
mkdir -p "$out"
sensorless batch "$parts" --shard "$index/$count" -j "${SLURM_CPUS_PER_TASK:-2}" \
  -o "$out/shard-$index.jsonl" --resume --json > "$out/shard-$index.summary.json"
