#!/usr/bin/env bash
# One shard of an ispkit sweep per array task.
#
#   sbatch --array=0-7 sweep.sbatch SCENARIO OUTDIR --key K --values V [SWEEP OPTIONS...]
#
# Task i of an array of n runs `ispkit sweep --shard i/n` (the grid points
# p with p mod n = i, each a whole campaign of --experiments) into
# OUTDIR/shard-i. Rerun one task alone with ISPKIT_SHARDS set, as for
# campaign.sbatch; submit-sweep.sh submits the array and its merge.
#SBATCH --job-name=ispkit-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=ispkit-sweep-%A_%a.out
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=0-N sweep.sbatch SCENARIO OUTDIR --key K --values V [SWEEP OPTIONS...]" >&2
    exit 2
fi
scenario=$1 outdir=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?sweep.sbatch runs as an array job (sbatch --array=0-N)}"
shards=${ISPKIT_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?}}
task=$SLURM_ARRAY_TASK_ID

mkdir -p "$outdir"
exec "${ISPKIT:-ispkit}" -q sweep "$scenario" "$@" \
    --shard "$task/$shards" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$outdir/shard-$task" >/dev/null
