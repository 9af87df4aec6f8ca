#!/usr/bin/env bash
# The cluster test (docs/cluster.md): a real single-node Slurm (Debian's slurm-wlm and
# munge, installed when missing) runs a sweep through `railsweep slurm --submit` as a
# 4-task job array plus the merge job, and the merged result must be byte-identical with
# a single `railsweep run` of the sweep (the manifest outside its "run" object). Then one
# array task is killed (SIGKILL) after its second checkpoint: the merge must not run,
# the task resubmitted by hand must resume, and the merge after it must give the same
# bytes again.
#
#   scripts/test-slurm.sh [path/to/railsweep]     (default: target/release/railsweep)
#
# Needs root (it installs packages and starts munged, slurmctld and slurmd on private
# ports, 16817/16818, with their state in a temporary folder). It stops the daemons it
# started, by their PIDs, whatever the outcome. Where a daemon cannot start, it fails
# and prints the daemon's log; it never skips.
set -euo pipefail

RAILSWEEP=$(readlink -f "${1:-target/release/railsweep}")
[ -x "$RAILSWEEP" ] || { echo "test-slurm: no railsweep binary at $RAILSWEEP (cargo build --release)" >&2; exit 1; }
[ "$(id -u)" = 0 ] || { echo "test-slurm: FAILED: needs root (to install slurm-wlm and munge and start their daemons)" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    echo "test-slurm: installing slurm-wlm and munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

T=$(mktemp -d /tmp/railsweep-slurm.XXXXXX)
chmod 700 "$T"
mkdir -p "$T/state" "$T/spool" "$T/log" "$T/work"
PIDS=()
ok=0
cleanup() {
    for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
    for pid in "${PIDS[@]}"; do
        for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
    done
    if [ "$ok" = 1 ]; then
        rm -rf "$T"
    else
        for f in "$T"/log/* "$T"/work/cluster*/slurm/logs/*; do
            [ -f "$f" ] || continue
            echo "--- $f (last 30 lines)" >&2
            tail -n 30 "$f" >&2
        done
        echo "test-slurm: FAILED; everything is kept in $T" >&2
    fi
}
trap cleanup EXIT
fail() { echo "test-slurm: FAILED: $*" >&2; exit 1; }

# munge: a key of our own and a private socket.
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge.key"
munged --foreground --force --socket="$T/munge.sock" --key-file="$T/munge.key" \
    --log-file="$T/log/munged.log" --pid-file="$T/munged.pid" --seed-file="$T/munged.seed" \
    >"$T/log/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 1 50); do [ -S "$T/munge.sock" ] && break; sleep 0.1; done
munge -n --socket="$T/munge.sock" | unmunge --socket="$T/munge.sock" >/dev/null \
    || fail "munged does not answer on $T/munge.sock"

host=$(hostname)
node=$(slurmd -C | head -n 1 | sed "s/^NodeName=[^ ]*/NodeName=$host/")
[[ "$node" == NodeName=* ]] || fail "slurmd -C printed no node line: $node"
cat >"$T/slurm.conf" <<EOF
ClusterName=railsweeptest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge.sock
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
MinJobAge=3600
$node
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"
slurmctld -D -i >"$T/log/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D >"$T/log/slurmd.out" 2>&1 &
PIDS+=($!)
idle=0
for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qx idle; then idle=1; break; fi
    sleep 1
done
[ "$idle" = 1 ] || fail "the node did not become idle within 60 s (sinfo: $(sinfo 2>&1 | tr '\n' ' '))"
echo "test-slurm: slurmctld and slurmd up on $host ($node)"

# Waits (at most $2 s) until none of the jobs $1 (comma-separated) is queued or running.
wait_jobs() {
    local waited=0
    while squeue -h -j "$1" 2>/dev/null | grep -q .; do
        sleep 1
        waited=$((waited + 1))
        [ "$waited" -lt "$2" ] || fail "jobs $1 still queued or running after $2 s: $(squeue -j "$1" | tr '\n' ' ')"
    done
}
# The states of job $1's records (one per array task), sorted, e.g. "COMPLETED COMPLETED".
states() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*' | cut -d= -f2 | sort | tr '\n' ' ' | sed 's/ $//'; }
# The files of result $1 and $2 are byte-identical, the manifests equal outside "run", the
# maps and index.html but for the back end they name.
same_result() {
    python3 - "$1" "$2" <<'EOF'
import json, os, sys
a, b = sys.argv[1], sys.argv[2]
def files(d):
    return sorted(os.path.relpath(os.path.join(r, f), d) for r, _, fs in os.walk(d) for f in fs)
fa, fb = files(a), files(b)
if fa != fb:
    sys.exit(f"different files: {sorted(set(fa) ^ set(fb))}")
def png_without_source(data):
    # The PNG's chunks but its `Source` text chunk (the back end, which names the
    # process's thread count): the pixels (IDAT) and every other chunk compared.
    out, i = [], 8
    while i < len(data):
        n = int.from_bytes(data[i:i + 4], "big")
        kind, body = data[i + 4:i + 8], data[i + 8:i + 8 + n]
        if not (kind == b"iTXt" and body.split(b"\0", 1)[0] == b"Source"):
            out.append((kind, body))
        i += 12 + n
    return out
for f in fa:
    x, y = open(os.path.join(a, f), "rb").read(), open(os.path.join(b, f), "rb").read()
    if f == "manifest.json":
        x, y = json.loads(x), json.loads(y)
        x.pop("run"), y.pop("run")
    elif f.startswith("maps/") and f.endswith(".png"):
        x, y = png_without_source(x), png_without_source(y)
    elif f == "index.html":
        drop = lambda t: [l for l in t.split(b"\n") if b"<td>back end</td>" not in l]
        x, y = drop(x), drop(y)
    if x != y:
        sys.exit(f"{f} differs between {a} and {b}")
print(f"{len(fa)} files identical (manifest.json outside \"run\", the maps and index.html but the back end they name)")
EOF
}

cd "$T/work"
cat >sweep.toml <<'EOF'
# The cluster test's sweep: 64 x 64 variants of Cho & Kwak's tram bogie, 40 s each.
name = "slurm-test"
preset = "cho-kwak-2012"
[set]
"vehicle" = "bogie"
[scenario]
kind = "stability_at_speed"
speed = "120 km/h"
duration = "40 s"
[[axis]]
key = "wheel.conicity"
from = 0.02
to = 0.4
steps = 64
[[axis]]
key = "primary.kx"
from = 1e5
to = 1e8
steps = 64
scale = "log"
EOF
# 16 batches a task: the kill below must land between task 1's second checkpoint and
# its end. With 256 (4 batches, the task done in 1.15 s on the 2-vCPU CI machine) that
# window was about 0.6 s against a poll of about 0.15 s, and a CI run on 2026-12-24
# saw the task finish first ("task 1 finished before it could be killed").
BATCH=64
"$RAILSWEEP" run sweep.toml --backend cpu --batch $BATCH --out single --quiet | tail -n 2

# 1. The array and the merge through `railsweep slurm --submit`.
out=$("$RAILSWEEP" slurm sweep.toml --shards 4 --out cluster --backend cpu --cpus-per-task 1 --batch $BATCH --submit)
echo "$out"
array=$(sed -n 's/^submitted the array job \([0-9]*\) .*/\1/p' <<<"$out")
merge=$(sed -n 's/.* and the merge job \([0-9]*\) .*/\1/p' <<<"$out")
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids in the output of railsweep slurm --submit"
wait_jobs "$array,$merge" 300
[ "$(states "$array")" = "COMPLETED COMPLETED COMPLETED COMPLETED" ] || fail "array job $array: $(states "$array")"
[ "$(states "$merge")" = "COMPLETED" ] || fail "merge job $merge: $(states "$merge")"
same_result single cluster/result
echo "test-slurm: the array of 4 tasks and the merge give the single run's bytes"

# 2. Task 1 killed after its second checkpoint; resubmitted by hand, it resumes.
out=$("$RAILSWEEP" slurm sweep.toml --shards 4 --out cluster2 --backend cpu --cpus-per-task 1 --batch $BATCH --submit)
array=$(sed -n 's/^submitted the array job \([0-9]*\) .*/\1/p' <<<"$out")
merge=$(sed -n 's/.* and the merge job \([0-9]*\) .*/\1/p' <<<"$out")
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids in the output of railsweep slurm --submit"
checkpoint="cluster2/shards/.1.partial/result/manifest.json"
done_batches=0
for _ in $(seq 1 1200); do
    done_batches=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["batches_done"])' "$checkpoint" 2>/dev/null || echo 0)
    [ "$done_batches" -ge 2 ] && break
    [ -e cluster2/shards/1/manifest.json ] && fail "task 1 finished before it could be killed"
    sleep 0.1
done
[ "$done_batches" -ge 2 ] || fail "task 1 wrote no second checkpoint within 120 s"
# As a crash or the kernel's OOM killer would: SIGKILL to the task's railsweep (its PID
# is in the lock file of the shard's work folder), no chance to stop cleanly.
pid=$(cat cluster2/shards/.1.partial/lock)
kill -KILL "$pid"
echo "test-slurm: killed task ${array}_1 (PID $pid) after $done_batches of its batches"
wait_jobs "$array,$merge" 300
[ "$(states "${array}_1")" = "FAILED" ] || fail "the killed task ${array}_1 ended $(states "${array}_1")"
[ "$(states "$merge")" != "COMPLETED" ] || fail "the merge job ran although task 1 failed"
[ ! -e cluster2/result ] || fail "a merged result exists although task 1 failed"
[ ! -e cluster2/shards/1 ] || fail "the killed task published a result"
rerun=$(sbatch --parsable --array=1 cluster2/slurm/sweep.sbatch | cut -d';' -f1)
merge2=$(sbatch --parsable --dependency=afterok:"$rerun" cluster2/slurm/merge.sbatch | cut -d';' -f1)
wait_jobs "$rerun,$merge2" 300
[ "$(states "$rerun")" = "COMPLETED" ] || fail "the rerun task $rerun: $(states "$rerun")"
[ "$(states "$merge2")" = "COMPLETED" ] || fail "the merge job $merge2: $(states "$merge2")"
grep -q "resuming at batch" cluster2/slurm/logs/sweep-"${rerun}"_1.out \
    || fail "the rerun task did not resume (log: $(cat cluster2/slurm/logs/sweep-"${rerun}"_1.out))"
grep -h "resuming at batch" cluster2/slurm/logs/sweep-"${rerun}"_1.out
same_result single cluster2/result
echo "test-slurm: the killed task resumed and the merge gives the single run's bytes"
ok=1
echo "test-slurm: passed"
