#!/usr/bin/env bash
# Submits a sweep as a Slurm array of TASKS shards (grid points shared out)
# and the merge job that runs once every shard has succeeded:
#
#   examples/slurm/submit-sweep.sh SCENARIO TASKS OUTDIR --key K --values V [SWEEP OPTIONS...]
#
# The merged sweep.csv, sweep.json and sweep.svg go to OUTDIR/merged.
# ISPKIT_ARRAY_OPTIONS and SBATCH_* variables as for submit.sh. Prints the
# two job ids.
set -euo pipefail
# shellcheck source=submit-array.sh
. "$(cd "$(dirname "$0")" && pwd)/submit-array.sh"
at_least 5 $# "usage: submit-sweep.sh SCENARIO TASKS OUTDIR --key K --values V [SWEEP OPTIONS...]"
scenario=$1 tasks=$2 outdir=$3
shift 3
submit_with_merge "$tasks" sweep "$outdir" sweep.sbatch "$scenario" "$outdir" "$@"
