#!/usr/bin/env bash
# `make slurm-check`: the generated job array on a real Slurm. Installs Slurm and munge
# from Debian's packages when missing (as root), starts a one-node cluster on localhost
# without systemd (munged, slurmctld, slurmd; keys, sockets, state and logs in a temporary
# folder), submits `kirchhoff slurm`'s scripts for an atlas of 8 shards, 2 at a time,
# stops two running shards on purpose (kill -9; Slurm's USR1 before a time limit),
# resubmits what `kirchhoff status` lists, lets the
# dependent merge job run, and checks that the merged tables equal an unsharded run.
# Stops every daemon it started by its PID and removes the folder on exit.
#
# Environment: KIRCHHOFF (the binary, default target/release/kirchhoff), PYTHON (with
# pyarrow, default .venv/bin/python), SPEC (default slurm/atlas-check.toml; a sweep's
# spec, such as slurm/check.toml, works too), SHARDS (8).
# Exit codes: 0 passed; 1 failed (with the daemons' log tails); 77 Slurm or munge is
# missing and this is not root, so it cannot install them.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
KIRCHHOFF=$(realpath "${KIRCHHOFF:-$ROOT/target/release/kirchhoff}")
PYTHON=${PYTHON:-$ROOT/.venv/bin/python}
[[ $PYTHON == */* && $PYTHON != /* ]] && PYTHON=$PWD/$PYTHON   # absolute, links kept (a venv)
SPEC=$(realpath "${SPEC:-$ROOT/slurm/atlas-check.toml}")
SHARDS=${SHARDS:-8}
PARALLEL=2
WAIT_JOBS=${WAIT_JOBS:-120}   # seconds allowed for each job array to finish
START=$(date +%s.%N)

say() { echo "slurm-check: $*"; }
elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# --- 1. Slurm and munge -------------------------------------------------------------------
PACKAGES=(slurmctld slurmd slurm-client munge)
export PATH=$PATH:/usr/sbin
missing=()
for c in slurmctld slurmd sbatch squeue scancel sinfo scontrol munged munge unmunge; do
    command -v "$c" >/dev/null 2>&1 || missing+=("$c")
done
if ((${#missing[@]})); then
    if [[ $(id -u) -ne 0 ]]; then
        echo "slurm-check: Slurm/munge commands missing (${missing[*]}) and not root:" \
            "run as root, or install them first: apt-get install -y --no-install-recommends" \
            "${PACKAGES[*]}" >&2
        exit 77
    fi
    say "installing ${PACKAGES[*]} (missing: ${missing[*]})"
    t0=$(date +%s.%N)
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-get install -y --no-install-recommends "${PACKAGES[@]}" >/tmp/slurm-check-apt.log 2>&1; then
        apt-get update >>/tmp/slurm-check-apt.log 2>&1
        apt-get install -y --no-install-recommends "${PACKAGES[@]}" >>/tmp/slurm-check-apt.log 2>&1 || {
            tail -n 20 /tmp/slurm-check-apt.log >&2
            echo "slurm-check: FAILED: apt-get install ${PACKAGES[*]} (log: /tmp/slurm-check-apt.log)" >&2
            exit 1
        }
    fi
    say "installed in $(elapsed "$t0") s"
    START=$(date +%s.%N)   # the wall time reported is the check's, without the install
fi
[[ -x $KIRCHHOFF ]] || { echo "slurm-check: FAILED: no binary $KIRCHHOFF (make build)" >&2; exit 1; }
"$PYTHON" -c 'import pyarrow' 2>/dev/null \
    || { echo "slurm-check: FAILED: $PYTHON has no pyarrow (make .venv/.stamp)" >&2; exit 1; }

# --- 2. a one-node cluster in a temporary folder -----------------------------------------
T=$(mktemp -d /tmp/kirchhoff-slurm-check.XXXXXX)
chmod 711 "$T"   # munged: its socket's folder must be searchable by all
DAEMONS=()   # "name:pid", stopped in reverse order on exit

tails() {
    local f
    for f in "$T"/munged.log "$T"/slurmctld.log "$T"/slurmd.log "$T"/run/slurm/*.log; do
        [[ -f $f ]] || continue
        echo "----- tail of $f" >&2
        tail -n 15 "$f" >&2
    done
}
fail() {
    echo "slurm-check: FAILED: $*" >&2
    tails
    exit 1
}
cleanup() {
    local rc=$? i name pid n
    set +e
    for ((i = ${#DAEMONS[@]} - 1; i >= 0; i--)); do
        name=${DAEMONS[i]%%:*}
        pid=${DAEMONS[i]##*:}
        kill -TERM "$pid" 2>/dev/null || continue
        for ((n = 0; n < 50; n++)); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then
            echo "slurm-check: $name ($pid) did not stop on SIGTERM: SIGKILL" >&2
            kill -KILL "$pid" 2>/dev/null
        fi
        wait "$pid" 2>/dev/null
    done
    rm -rf "$T"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# wait_for SECONDS WHAT COMMAND...: polls COMMAND every 0.2 s until it succeeds.
wait_for() {
    local limit=$1 what=$2 t0
    shift 2
    t0=$(date +%s)
    until "$@" >/dev/null 2>&1; do
        (($(date +%s) - t0 < limit)) || fail "timed out after ${limit} s waiting for $what"
        sleep 0.2
    done
}
alive() { kill -0 "$1" 2>/dev/null || fail "$2 (pid $1) exited"; }

free_port() {
    local p=$1
    while ss -Htln "sport = :$p" 2>/dev/null | grep -q .; do p=$((p + 1)); done
    echo "$p"
}

# munge: a fresh key; socket, pid, seed and log in $T
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge.key"
munged --foreground --key-file="$T/munge.key" --socket="$T/munge.socket" \
    --pid-file="$T/munged.pid" --log-file="$T/munged.log" --seed-file="$T/munged.seed" \
    >"$T/munged.out" 2>&1 &
DAEMONS+=("munged:$!")
munged_pid=$!
wait_for 10 "munged's socket" test -S "$T/munge.socket"
munge -n -S "$T/munge.socket" | unmunge -S "$T/munge.socket" >/dev/null \
    || fail "munge cannot encode and decode a credential with its own daemon"

CPUS=$(nproc)
CTLD_PORT=$(free_port 16817)
SLURMD_PORT=$(free_port $((CTLD_PORT + 1)))
mkdir -p "$T/state" "$T/spool"
export SLURM_CONF=$T/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=kcheck
SlurmctldHost=localhost
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge.socket
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MailProg=/bin/true
KillWait=5
MinJobAge=600
InactiveLimit=0
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
DAEMONS+=("slurmctld:$!")
ctld_pid=$!
wait_for 20 "slurmctld to answer" scontrol ping
alive "$ctld_pid" slurmctld
slurmd -D -N localhost -f "$SLURM_CONF" >"$T/slurmd.out" 2>&1 &
DAEMONS+=("slurmd:$!")
slurmd_pid=$!
node_idle() { [[ $(sinfo -h -n localhost -o %T 2>/dev/null) == idle ]]; }
wait_for 30 "the node to be idle in sinfo" node_idle
say "cluster up: munged $munged_pid, slurmctld $ctld_pid, slurmd $slurmd_pid ($CPUS CPUs, ports $CTLD_PORT/$SLURMD_PORT) in $(elapsed "$START") s"

# --- 3. the job array --------------------------------------------------------------------
RUN=$T/run
"$KIRCHHOFF" slurm "$SPEC" --shards "$SHARDS" --array-parallelism "$PARALLEL" \
    --time 00:10:00 --partition debug --cpus-per-task 1 --out "$RUN" >"$T/slurm.out" \
    || fail "kirchhoff slurm: $(cat "$T/slurm.out")"
cat "$T/slurm.out"
# the run's command and tables (the first table's shard folders hold the manifests)
KIND=$(sed -n 's/.*a job array of [0-9]* shards of the \([a-z]*\) .*/\1/p' "$T/slurm.out")
case $KIND in
    atlas) TABLES=(atlas-bodies atlas-zones atlas-boundaries atlas-curves atlas-events) ;;
    sweep) TABLES=(stability) ;;
    *) fail "kirchhoff slurm wrote a job of '$KIND': this check knows sweeps and atlases" ;;
esac
printed() { sed -n "s/^$1: *//p" "$T/slurm.out"; }
SUBMIT=$(printed submit)
RESUBMIT=$(printed resubmit)
[[ -n $SUBMIT && -n $RESUBMIT ]] || fail "kirchhoff slurm printed no submit/resubmit command"

cd "$T"
jid=
eval "$SUBMIT" >"$T/submit.out" || fail "the submit command failed: $SUBMIT"
merge1=$(sed -n 's/^Submitted batch job \([0-9]*\).*/\1/p' "$T/submit.out")
[[ -n $jid && -n $merge1 ]] || fail "no job ids from: $SUBMIT"
say "submitted array job $jid ($SHARDS shards, $PARALLEL at a time) and merge job $merge1"

# Two shards are stopped while they run: one killed with SIGKILL (a crash, a lost node:
# the task fails, its staged files stay until the shard runs again), one warned of its
# time limit as Slurm does it (the USR1 of --signal=B:USR1@120, sent here with
# scancel --batch --signal=USR1; the shard stops cleanly, exit 138). A running shard is
# caught while it computes (its staging folder exists, without a commit marker: its
# signal handlers are installed and its commit has not begun; a shard of
# slurm/atlas-check.toml computes for half a second to a second) and frozen with SIGSTOP, so that it cannot finish in
# between. (A plain scancel is no such test: Slurm sends SIGCONT before
# SIGTERM, and a shard near its end may finish and be rightly counted done.)
HZ=$(getconf CLK_TCK)
# age_ms PID: milliseconds since the process started
age_ms() {
    awk -v hz="$HZ" -v up="$(cut -d' ' -f1 /proc/uptime)" \
        '{ printf "%d", (up - $22 / hz) * 1000 }' "/proc/$1/stat" 2>/dev/null
}
# staging TASK: the shard has a staging folder without a commit marker
staging() {
    local d st
    d=$(printf '%s/%s/shard=%04d' "$RUN" "${TABLES[0]}" "$1")
    for st in "$d"/.kirchhoff-stage-*; do
        [[ -d $st && ! -e $st/.kirchhoff-commit ]] && return 0
    done
    return 1
}
caught=,   # the tasks stopped so far
# catch_shard: sets pid and task to a frozen, running shard not caught before.
catch_shard() {
    local t0 state p t age
    t0=$(date +%s)
    while :; do
        (($(date +%s) - t0 < WAIT_JOBS)) || fail "no running shard of job $jid seen"
        [[ -n $(squeue -h -j "$jid" 2>/dev/null) ]] \
            || fail "job $jid ended before two shards could be stopped"
        for p in $(pgrep -f -- "--out $RUN --shards $SHARDS --shard" || true); do
            t=$(tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | sed -n 's/^SLURM_ARRAY_TASK_ID=//p')
            [[ -n $t && $caught != *",$t,"* ]] || continue
            # computing: its staging folder exists (so its signal handlers are installed)
            # and is not yet marked for commit
            staging "$t" || continue
            kill -STOP "$p" 2>/dev/null || continue
            state=$(awk '{ print $3 }' "/proc/$p/stat" 2>/dev/null || true)
            age=$(age_ms "$p")
            if [[ $state != T || -z $age ]] || ! staging "$t"; then
                kill -CONT "$p" 2>/dev/null || true   # committing, or gone: another one
                continue
            fi
            pid=$p task=$t old=$age caught+="$t,"
            return 0
        done
        sleep 0.02
    done
}
catch_shard
kill -KILL "$pid"
killed=$task
say "killed shard $task (array task ${jid}_${task}, pid $pid, $old ms old) with SIGKILL while it ran"
catch_shard
scancel --batch --signal=USR1 "${jid}_${task}" || fail "scancel --signal=USR1 ${jid}_${task}"
# resume it only once the signal is pending, so that it cannot finish first
usr1_pending() { (($(awk '/^ShdPnd:/ { print "0x" $2 }' "/proc/$pid/status") & 0x200)); }
wait_for 30 "SIGUSR1 to reach shard $task (pid $pid)" usr1_pending
kill -CONT "$pid"
warned=$task
say "sent shard $task (array task ${jid}_${task}, pid $pid, caught $old ms old) Slurm's USR1 while it ran"

job_gone() { [[ -z $(squeue -h -j "$1" 2>/dev/null) ]]; }
wait_for "$WAIT_JOBS" "array job $jid to finish" job_gone "$jid"
wait_for 30 "merge job $merge1 to be cancelled (its dependency failed)" job_gone "$merge1"
scontrol -o show job "$jid" | sed -n 's/.*ArrayTaskId=\([^ ]*\) .*JobState=\([A-Z]*\).*/  task \1: \2/p' | sort -n -k2
[[ ! -e $RUN/merged ]] || fail "the merge job ran although two shards were stopped"

set +e
"$KIRCHHOFF" status "$RUN" >"$T/status.out" 2>&1
st=$?
set -e
cat "$T/status.out"
((st == 1)) || fail "kirchhoff status exited $st for an incomplete run (expected 1)"
todo=$("$KIRCHHOFF" status "$RUN" --array-only) || fail "status --array-only failed"
expected=$(printf '%s\n' "$killed" "$warned" | sort -n | paste -sd,)
[[ $todo == "$expected" || $todo == "${expected/,/-}" ]] \
    || fail "status lists '$todo' to resubmit, not the stopped shards $expected"
log=$RUN/slurm/shard-${jid}_${warned}.log
grep -q "stopped by SIGUSR1" "$log" \
    || fail "shard $warned did not stop cleanly on SIGUSR1 (its log: $(tail -n 3 "$log"))"
debris=$(find "$RUN" -name '.kirchhoff-stage-*' | { grep -v "/shard=$(printf %04d "$killed")/" || true; } | head -n 3)
[[ -z $debris ]] || fail "staged files left by a shard that stopped cleanly: $debris"

# resubmit with the printed command: the missing shards, then the merge
jid=
eval "$RESUBMIT" >"$T/resubmit.out" || fail "the resubmit command failed: $RESUBMIT"
merge2=$(sed -n 's/^Submitted batch job \([0-9]*\).*/\1/p' "$T/resubmit.out")
[[ -n $jid && -n $merge2 ]] || fail "no job ids from: $RESUBMIT"
say "resubmitted shards $todo as job $jid, merge job $merge2"
wait_for "$WAIT_JOBS" "array job $jid to finish" job_gone "$jid"
wait_for "$WAIT_JOBS" "merge job $merge2 to finish" job_gone "$merge2"
"$KIRCHHOFF" status "$RUN" >"$T/status.out" 2>&1 || fail "status after the resubmission: $(cat "$T/status.out")"
for t in "${TABLES[@]}"; do
    [[ -f $RUN/merged/$t.parquet ]] || fail "the merge job wrote no $RUN/merged/$t.parquet"
done
debris=$(find "$RUN" -name '.kirchhoff-stage-*' | head -n 3)
[[ -z $debris ]] || fail "staged files left after the resubmission: $debris"
tail -n 1 "$RUN"/slurm/merge-"$merge2".log

# --- 4. the merged tables equal an unsharded run ----------------------------------------
extra=()
[[ $KIND == atlas ]] && extra=(--no-plot)
"$KIRCHHOFF" "$KIND" "$SPEC" --out "$T/single" "${extra[@]}" >/dev/null || fail "the unsharded $KIND failed"
"$PYTHON" - "$RUN/merged" "$T/single" "${TABLES[@]}" <<'EOF' || fail "a merged table differs from the unsharded one"
import sys
import pyarrow.parquet as pq
merged_dir, single_dir, tables = sys.argv[1], sys.argv[2], sys.argv[3:]
bad = False
for t in tables:
    merged, single = (pq.read_table(f"{d}/{t}.parquet").replace_schema_metadata(None)
                      for d in (merged_dir, single_dir))
    if not merged.equals(single):
        bad = True
        for name in single.column_names:
            if name not in merged.column_names or not merged.column(name).equals(single.column(name)):
                print(f"{t}: column {name} differs", file=sys.stderr)
    else:
        print(f"slurm-check: merged {t} equals the unsharded one: {single.num_rows} rows, "
              f"{single.num_columns} columns")
sys.exit(1 if bad else 0)
EOF
say "passed in $(elapsed "$START") s (wall, after installation)"
