#!/bin/bash
# One shard of a blocksim sweep per task of a Slurm job array.
#
#   sbatch --array=0-3 sweep_array.sbatch SPEC OUT [BLOCKSIM]
#
# Task K of N runs the runs i with i % N == K (`--shard slurm` reads SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT) on the task's CPUs, into OUT/shard-K. merge.sbatch joins them.
# The CPUs per task are the job's (sbatch --cpus-per-task, which submit.sh passes): the
# sweep's --jobs defaults to the CPUs the task may use.
#SBATCH --job-name=blocksim-sweep
#SBATCH --output=blocksim-sweep-%A_%a.out
set -euo pipefail
spec=$1 out=$2 blocksim=${3:-blocksim}
echo "shard $SLURM_ARRAY_TASK_ID: ${SLURM_CPUS_PER_TASK:-1} CPU(s) per task"
exec "$blocksim" sweep --spec "$spec" --shard slurm -o "$out/shard-$SLURM_ARRAY_TASK_ID" -q
