# Sourced by submit.sh and submit-sweep.sh: the array of shards and the merge
# job that depends on it.

# at_least N COUNT USAGE
# Exits with 2 after printing USAGE when COUNT, the script's number of
# arguments, is below N.
at_least() {
    if [ "$2" -lt "$1" ]; then
        echo "$3" >&2
        exit 2
    fi
}

# submit_with_merge TASKS KIND OUTDIR SCRIPT [ARGS...]
# Submits SCRIPT (beside this file) with ARGS as a Slurm array of TASKS
# tasks (each with ISPKIT_SHARDS=TASKS in its environment, and the options in
# ISPKIT_ARRAY_OPTIONS), then `merge.sbatch KIND OUTDIR`, which runs once
# every task has succeeded. Prints the two job ids.
submit_with_merge() {
    local tasks=$1 kind=$2 outdir=$3 script=$4
    shift 4
    local here array merge
    here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
    # shellcheck disable=SC2086 # the options are words
    array=$(sbatch --parsable ${ISPKIT_ARRAY_OPTIONS:-} --array="0-$((tasks - 1))" --export="ALL,ISPKIT_SHARDS=$tasks" \
        "$here/$script" "$@")
    array=${array%%;*}
    merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
        "$here/merge.sbatch" "$kind" "$outdir")
    echo "$array ${merge%%;*}"
}
