#!/usr/bin/env bash
# A campaign in N shards with GNU parallel, on this machine or a few over
# ssh, then merged:
#
#   examples/parallel/campaign.sh SCENARIO EXPERIMENTS SHARDS [OUTDIR] [-- PARALLEL OPTIONS...]
#
# e.g. `examples/parallel/campaign.sh scenarios/cb1-pa.toml 1000 8` runs
# `ispkit run SCENARIO --experiments 1000 --shard i/8 --out OUTDIR/shard-i`
# for i = 0..7, as many at a time as there are cores (--jobs), each on
# one thread, and merges them into OUTDIR/summary.json. Over ssh:
#
#   examples/parallel/campaign.sh my.toml 10000 64 out -- -S 8/alpha,8/beta --workdir .
#
# runs eight shards at a time on each of alpha and beta in the same folder
# (shared, or ispkit and the scenario at the same paths there; add
# --return and --cleanup for hosts without a shared folder). A shard that
# failed is rerun alone with the same command line for its i, or all failed
# ones with `parallel --retry-failed --joblog OUTDIR/joblog`. ISPKIT names
# the binary (default: `ispkit` on PATH).
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: campaign.sh SCENARIO EXPERIMENTS SHARDS [OUTDIR] [-- PARALLEL OPTIONS...]" >&2
    exit 2
fi
scenario=$1 experiments=$2 shards=$3
shift 3
outdir=campaign-$(basename "$scenario" .toml)
if [ $# -gt 0 ] && [ "$1" != -- ]; then
    outdir=$1
    shift
fi
[ "${1:-}" = -- ] && shift
ispkit=${ISPKIT:-ispkit}
mkdir -p "$outdir"
failed=0
parallel --halt never --joblog "$outdir/joblog" "$@" \
    "$ispkit" -q run "$scenario" --experiments "$experiments" --shard '{}/'"$shards" \
    --threads 1 --out "$outdir/shard-{}" '>/dev/null' ::: $(seq 0 $((shards - 1))) || failed=$?
# With a shard failed, merge names it (and exits 2).
"$ispkit" merge "$outdir"/shard-* --out "$outdir/summary.json"
exit "$failed"
