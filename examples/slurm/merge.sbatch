#!/usr/bin/env bash
# Joins the shards in OUTDIR/shard-* once the array is done.
#
#   sbatch --dependency=afterok:ARRAY_JOB merge.sbatch campaign OUTDIR [--partial]
#   sbatch --dependency=afterok:ARRAY_JOB merge.sbatch sweep OUTDIR [--partial]
#
# A campaign's merged summary goes to OUTDIR/summary.json, a sweep's
# sweep.csv, sweep.json and sweep.svg to OUTDIR/merged. If a shard is
# missing or did not finish, `ispkit merge` names it and fails (exit 2);
# rerun that task and this job, or pass --partial to merge what is there.
#SBATCH --job-name=ispkit-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=ispkit-merge-%j.out
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: sbatch merge.sbatch campaign|sweep OUTDIR [--partial]" >&2
    exit 2
fi
kind=$1 outdir=$2
shift 2
case $kind in
    campaign) out=$outdir/summary.json ;;
    sweep) out=$outdir/merged ;;
    *) echo "merge.sbatch: the kind is campaign or sweep, not '$kind'" >&2; exit 2 ;;
esac
shopt -s nullglob
parts=("$outdir"/shard-*)
if [ ${#parts[@]} -eq 0 ]; then
    echo "merge.sbatch: no shard folders in $outdir" >&2
    exit 2
fi
exec "${ISPKIT:-ispkit}" merge "${parts[@]}" --out "$out" "$@"
