#!/bin/bash
# One shard of a blocksim sweep per task of a Slurm job array.
#
#   sbatch --array=0-3 sweep_array.sbatch SPEC OUT [BLOCKSIM]
#
# Task K of N runs the runs i with i % N == K (`--shard slurm` reads SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT) on the task's CPUs, into OUT/shard-K. merge.sbatch joins them.
#SBATCH --job-name=blocksim-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=blocksim-sweep-%A_%a.out
set -euo pipefail
spec=$1 out=$2 blocksim=${3:-blocksim}
exec "$blocksim" sweep --spec "$spec" --shard slurm --jobs "${SLURM_CPUS_PER_TASK:-1}" \
     -o "$out/shard-$SLURM_ARRAY_TASK_ID" -q
