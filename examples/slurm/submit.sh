#!/usr/bin/env bash
# Submits a campaign as a Slurm array of TASKS shards and the merge job that
# runs once every shard has succeeded:
#
#   examples/slurm/submit.sh SCENARIO EXPERIMENTS TASKS [OUTDIR]
#
# The merged summary is OUTDIR/summary.json (OUTDIR defaults to
# campaign-<scenario name>). Options of the array's tasks go in
# ISPKIT_ARRAY_OPTIONS (e.g. "--cpus-per-task=4 --mem=2G"), options of both
# jobs in sbatch's own variables (SBATCH_PARTITION=batch
# SBATCH_TIMELIMIT=0:30:00). Prints the two job ids.
set -euo pipefail
# shellcheck source=submit-array.sh
. "$(cd "$(dirname "$0")" && pwd)/submit-array.sh"
at_least 3 $# "usage: submit.sh SCENARIO EXPERIMENTS TASKS [OUTDIR]"
scenario=$1 experiments=$2 tasks=$3
outdir=${4:-campaign-$(basename "$scenario" .toml)}
submit_with_merge "$tasks" campaign "$outdir" campaign.sbatch "$scenario" "$experiments" "$outdir"
