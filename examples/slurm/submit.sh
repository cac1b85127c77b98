#!/bin/bash
# Submits a sweep as a Slurm job array of N shards and a merge job that runs when all of
# them succeeded; prints the two job ids.
#
#   [CPUS=C] examples/slurm/submit.sh SPEC OUT N [BLOCKSIM]
#
# Each shard is one task with C CPUs (default 2), on which it runs C runs at a time.
# SPEC and OUT must be on a file system the compute nodes share; BLOCKSIM defaults to the
# blocksim on PATH. Afterwards OUT/summary.csv is the summary one `blocksim sweep` would
# have written, byte for byte.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 SPEC OUT N [BLOCKSIM]" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
spec=$(realpath "$1") out=$(realpath -m "$2") n=$3 blocksim=${4:-$(command -v blocksim || echo blocksim)}
mkdir -p "$out"
cpus=${CPUS:-2}
array=$(sbatch --parsable --chdir="$out" --array=0-$((n - 1)) --cpus-per-task="$cpus" \
          "$here/sweep_array.sbatch" "$spec" "$out" "$blocksim")
array=${array%%;*}
merge=$(sbatch --parsable --chdir="$out" --dependency=afterok:"$array" "$here/merge.sbatch" "$out" "$blocksim")
echo "array job $array ($n shards), merge job ${merge%%;*}"
