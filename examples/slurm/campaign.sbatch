#!/usr/bin/env bash
# One shard of an ispkit campaign per array task.
#
#   sbatch --array=0-15 campaign.sbatch SCENARIO EXPERIMENTS OUTDIR [RUN OPTIONS...]
#
# Task i of an array of n runs `ispkit run --shard i/n` into OUTDIR/shard-i,
# on SLURM_CPUS_PER_TASK threads. Every experiment's seed follows from the
# scenario's base seed and its index, so the merged result is bit for bit
# the one a single run gives. To rerun one task alone (it failed, or was
# cancelled), say how many shards the campaign has:
#
#   sbatch --array=2 --export=ALL,ISPKIT_SHARDS=16 campaign.sbatch SCENARIO EXPERIMENTS OUTDIR
#
# ISPKIT names the binary (default: `ispkit` on PATH). submit.sh submits
# the array and the merge job that waits for it.
#SBATCH --job-name=ispkit-campaign
#SBATCH --cpus-per-task=1
#SBATCH --output=ispkit-campaign-%A_%a.out
set -euo pipefail

if [ $# -lt 3 ]; then
    echo "usage: sbatch --array=0-N campaign.sbatch SCENARIO EXPERIMENTS OUTDIR [RUN OPTIONS...]" >&2
    exit 2
fi
scenario=$1 experiments=$2 outdir=$3
shift 3
: "${SLURM_ARRAY_TASK_ID:?campaign.sbatch runs as an array job (sbatch --array=0-N)}"
shards=${ISPKIT_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?}}
task=$SLURM_ARRAY_TASK_ID

mkdir -p "$outdir"
exec "${ISPKIT:-ispkit}" -q run "$scenario" \
    --experiments "$experiments" \
    --shard "$task/$shards" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$outdir/shard-$task" \
    "$@" >/dev/null
