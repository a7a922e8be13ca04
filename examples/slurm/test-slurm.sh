#!/usr/bin/env bash
# The shipped Slurm scripts on a real Slurm: a single-node cluster on this
# machine (munged, slurmctld and slurmd started here, on their own ports and
# configuration, stopped on exit), then
#
#   1. a campaign as a 4-task array (each task on every CPU of the node, as
#      many threads) and its dependent merge (submit.sh): the merged
#      summary.json must equal that of one `ispkit run` byte for byte;
#   2. a sweep as a 4-task array and its merge (submit-sweep.sh): sweep.csv,
#      sweep.json and sweep.svg must equal those of one `ispkit sweep`;
#   3. the campaign again with task 2 made to fail: the merge job must not
#      run, `ispkit merge` must name shard 2/4, `--partial` must mark its
#      summary partial, and task 2 rerun alone plus the merge job must give
#      the single run's summary byte for byte.
#
# Usage: examples/slurm/test-slurm.sh (as root). ISPKIT names the binary
# (default target/release/ispkit). Where Slurm cannot be started (not
# installed, not root) it prints a notice and passes, unless
# ISPKIT_REQUIRE_SLURM=1, which installs Debian's slurm-wlm and munge if
# they are missing and fails if the cluster does not come up.
# ISPKIT_SLURM_TIMEOUT bounds each wait (seconds, default 300).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
export ISPKIT=${ISPKIT:-$root/target/release/ispkit}
require=${ISPKIT_REQUIRE_SLURM:-0}
timeout=${ISPKIT_SLURM_TIMEOUT:-300}
started=$SECONDS

say() { printf 'slurm test: %s\n' "$*"; }
fail() {
    say "FAILED: $*" >&2
    exit 1
}
# Slurm cannot be run here: a notice (and a pass) on a developer's machine,
# a failure where it is required.
unavailable() {
    if [ "$require" = 1 ]; then
        fail "Slurm cannot be run here: $* (ISPKIT_REQUIRE_SLURM=1)"
    fi
    say "notice: Slurm cannot be run here ($*); skipped. Set ISPKIT_REQUIRE_SLURM=1 to make this a failure."
    exit 0
}

[ -x "$ISPKIT" ] || fail "no ispkit binary at $ISPKIT (build it: cargo build --release -p ispkit)"
command -v python3 >/dev/null || fail "python3 is needed to read the summaries"
[ "$(id -u)" = 0 ] || unavailable "not root (munged, slurmctld and slurmd are started as root)"
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    if [ "$require" = 1 ] && command -v apt-get >/dev/null; then
        say "installing Debian's slurm-wlm and munge"
        t0=$SECONDS
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            slurm-wlm munge >/dev/null
        say "installed in $((SECONDS - t0)) s"
    else
        unavailable "slurmctld, slurmd or munged not installed (apt-get install slurm-wlm munge)"
    fi
fi

work=$(mktemp -d /tmp/ispkit-slurm.XXXXXX)
chmod 755 "$work"
mkdir -p "$work/state" "$work/spool" "$work/log" "$work/jobs"

pids_of_daemons() {
    for f in "$work"/slurmd.pid "$work"/slurmctld.pid "$work"/munged.pid; do
        cat "$f" 2>/dev/null
    done
    return 0
}
show_logs() {
    for f in "$work"/log/*.log "$work"/jobs/*.out; do
        [ -f "$f" ] || continue
        echo "--- $f (last lines)"
        tail -n 20 "$f"
    done
}
cleanup() {
    rc=$?
    set +e
    if [ -n "${SLURM_CONF:-}" ] && [ -s "$work/slurmctld.pid" ]; then
        scancel --quiet --full --user=root 2>/dev/null
    fi
    [ $rc -ne 0 ] && show_logs >&2
    pids=$(pids_of_daemons)
    for pid in $pids; do
        kill "$pid" 2>/dev/null
    done
    # Each daemon is given 10 s to exit.
    for pid in $pids; do
        for _ in $(seq 100); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -9 "$pid" 2>/dev/null
    done
    rm -rf "$work"
    exit $rc
}
trap cleanup EXIT

# Waits until `$2` (a shell condition) holds, at most $timeout seconds,
# saying what is awaited ($1).
wait_for() {
    local what=$1 condition=$2 t0=$SECONDS
    until eval "$condition"; do
        if [ $((SECONDS - t0)) -ge "$timeout" ]; then
            fail "timed out after $timeout s waiting for $what"
        fi
        sleep 1
    done
}

# --- the cluster -----------------------------------------------------------
host=$(hostname -s)
cpus=$(nproc)
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 600 "$work/munge.key"
munged --force --socket="$work/munge.socket" --key-file="$work/munge.key" \
    --pid-file="$work/munged.pid" --log-file="$work/log/munged.log" \
    --seed-file="$work/munged.seed" ||
    unavailable "munged does not start (see above)"

cat >"$work/slurm.conf" <<EOF
ClusterName=ispkit-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=${ISPKIT_SLURMCTLD_PORT:-16817}
SlurmdPort=${ISPKIT_SLURMD_PORT:-16818}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge.socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,bf_interval=1
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf
# The jobs must not inherit a configuration of an outer Slurm.
unset SLURM_JOB_ID SLURM_ARRAY_TASK_ID SLURM_ARRAY_TASK_COUNT SLURM_CPUS_PER_TASK

slurmctld -f "$SLURM_CONF" || unavailable "slurmctld does not start: $(tail -n 5 "$work/log/slurmctld.log" 2>/dev/null)"
slurmd -f "$SLURM_CONF" -N "$host" || unavailable "slurmd does not start: $(tail -n 5 "$work/log/slurmd.log" 2>/dev/null)"
t0=$SECONDS
until sinfo -h -N -o '%T' 2>/dev/null | grep -qx idle; do
    if [ $((SECONDS - t0)) -ge 60 ]; then
        unavailable "the node did not become idle in 60 s: $(sinfo -h -N -o '%T %E' 2>&1 | head -n 1)"
    fi
    sleep 1
done
say "cluster up in $((SECONDS - started)) s: $(sinfo -h -N -o '%N %c CPUs %T')"

# --- the campaign ------------------------------------------------------------
# CB-1 PA, 2 s long, each experiment with its own environment draw.
sed -e 's/^duration = 12.0/duration = 2.0/' -e 's/^settle = 6.0/settle = 1.0/' \
    "$root/scenarios/cb1-pa.toml" >"$work/campaign.toml"
cat >>"$work/campaign.toml" <<'EOF'

[environment]
friction_scale_std = 0.1
ke_scale_std = 0.05
random_turbulence_phase = true
EOF
experiments=12
"$ISPKIT" -q run "$work/campaign.toml" --experiments $experiments --out "$work/single" >/dev/null
key=(--key carrier.yaw.frequency_hz --values 0.1:1:5 --key controller.pi.kp --values 0.5,1 --experiments 2)
"$ISPKIT" -q sweep "$work/campaign.toml" "${key[@]}" --out "$work/single-sweep" >/dev/null

job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
# Every task of array job $1 has ended.
array_done() { [ -z "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; }
# The same bytes, or a failure naming the files.
same_bytes() { cmp "$1" "$2" >/dev/null || fail "$1 differs from $2"; }

cd "$work/jobs"

say "1. a campaign of $experiments experiments as an array of 4 tasks of $cpus CPUs and its merge"
ids=$(ISPKIT_ARRAY_OPTIONS="--cpus-per-task=$cpus" "$here/submit.sh" "$work/campaign.toml" $experiments 4 "$work/campaign")
read -r array merge <<<"$ids"
say "2. a sweep as an array of 4 tasks and its merge"
ids=$("$here/submit-sweep.sh" "$work/campaign.toml" 4 "$work/sweep" "${key[@]}")
read -r sweep_array sweep_merge <<<"$ids"

# Task 2 of this array fails: the binary it is given fails for it alone
# (after creating its output folder, as a cancelled shard leaves it).
cat >"$work/failing-ispkit" <<EOF
#!/usr/bin/env bash
if [ "\${SLURM_ARRAY_TASK_ID:-}" = 2 ]; then
    prev=
    for a in "\$@"; do
        [ "\$prev" = --out ] && mkdir -p "\$a"
        prev=\$a
    done
    echo "task 2 made to fail on purpose" >&2
    exit 1
fi
exec "$ISPKIT" "\$@"
EOF
chmod +x "$work/failing-ispkit"
say "3. the campaign again with task 2 made to fail"
ids=$(ISPKIT="$work/failing-ispkit" "$here/submit.sh" "$work/campaign.toml" $experiments 4 "$work/failed")
read -r failed_array failed_merge <<<"$ids"

wait_for "the merge job $merge" '[ "$(job_state "$merge")" = COMPLETED ] || ! squeue -h -j "$merge" -o %i 2>/dev/null | grep -q .'
[ "$(job_state "$merge")" = COMPLETED ] || fail "the merge job $merge ended $(job_state "$merge")"
same_bytes "$work/campaign/summary.json" "$work/single/summary.json"
say "1. passed: the merged summary.json of the 4-task array equals the single run's, byte for byte ($(wc -c <"$work/single/summary.json") bytes)"

wait_for "the sweep's merge job $sweep_merge" '[ "$(job_state "$sweep_merge")" = COMPLETED ] || ! squeue -h -j "$sweep_merge" -o %i 2>/dev/null | grep -q .'
[ "$(job_state "$sweep_merge")" = COMPLETED ] || fail "the sweep's merge job $sweep_merge ended $(job_state "$sweep_merge")"
for f in sweep.csv sweep.json sweep.svg; do
    same_bytes "$work/sweep/merged/$f" "$work/single-sweep/$f"
done
say "2. passed: the merged sweep.csv, sweep.json and sweep.svg equal the single sweep's, byte for byte"

wait_for "the array job $failed_array" "array_done $failed_array"
wait_for "the merge job $failed_merge to be cancelled" '! squeue -h -j "$failed_merge" -o %i 2>/dev/null | grep -q .'
state=$(job_state "${failed_array}_2")
[ "$state" = FAILED ] || fail "task 2 of $failed_array ended ${state:-unknown}, not FAILED"
[ ! -e "$work/failed/summary.json" ] || fail "the merge ran although task 2 failed"
set +e
message=$("$ISPKIT" merge "$work"/failed/shard-* 2>&1 >/dev/null)
code=$?
set -e
[ $code -eq 2 ] || fail "merge with shard 2 missing exited $code, not 2: $message"
grep -q 'shard 2/4 missing: experiments 2, 6, 10' <<<"$message" || fail "merge did not name shard 2/4: $message"
grep -q "failed/shard-2: no summary.json" <<<"$message" || fail "merge did not name the unfinished folder: $message"
"$ISPKIT" -q merge "$work"/failed/shard-* --partial --out "$work/partial.json"
python3 - "$work/partial.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
p = s["partial"]
assert p["shard_count"] == 4 and p["missing_shards"] == [2], p
assert p["experiments"] == [2, 6, 10], p
assert len(s["experiments"]) == 9, len(s["experiments"])
PY
set +e
"$ISPKIT" merge "$work/partial.json" >/dev/null 2>&1
code=$?
set -e
[ $code -eq 2 ] || fail "a partial summary merged alone was taken for a whole one (exit $code)"
say "3. task 2 failed, the merge job was cancelled ($(job_state "$failed_merge")), merge names shard 2/4, --partial marks its summary"

rerun=$(sbatch --parsable --array=2 --export=ALL,ISPKIT_SHARDS=4 \
    "$here/campaign.sbatch" "$work/campaign.toml" $experiments "$work/failed")
rerun=${rerun%%;*}
remerge=$(sbatch --parsable --dependency="afterok:$rerun" --kill-on-invalid-dep=yes \
    "$here/merge.sbatch" campaign "$work/failed")
wait_for "the merge job $remerge" '[ "$(job_state "$remerge")" = COMPLETED ] || ! squeue -h -j "$remerge" -o %i 2>/dev/null | grep -q .'
[ "$(job_state "$remerge")" = COMPLETED ] || fail "the merge job $remerge after the rerun ended $(job_state "$remerge")"
same_bytes "$work/failed/summary.json" "$work/single/summary.json"
say "3. passed: task 2 rerun alone, the merge completes and equals the single run, byte for byte"

say "all passed in $((SECONDS - started)) s"
