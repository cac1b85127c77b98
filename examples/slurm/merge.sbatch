#!/bin/bash
# Joins the shards of a sweep (sweep_array.sbatch) into OUT/summary.csv: run it as a job
# that depends on the array (submit.sh does).
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID merge.sbatch OUT [BLOCKSIM]
#SBATCH --job-name=blocksim-merge
#SBATCH --output=blocksim-merge-%j.out
set -euo pipefail
out=$1 blocksim=${2:-blocksim}
exec "$blocksim" sweep-merge "$out"/shard-* -o "$out"
