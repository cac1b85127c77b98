#!/bin/bash
# Runs examples/slurm/ on a real single-node Slurm cluster started here on localhost
# (Debian's slurm-wlm and munge, a minimal slurm.conf in a temporary folder), and checks
# that the merged summary equals a local `blocksim sweep` byte for byte.
#
#   tests/slurm_check.sh BLOCKSIM SOURCE_DIR WORK_DIR
#
# Where the daemons cannot start (no slurm-wlm, not root, no munge key), it prints why and
# exits 77, which ctest reports as skipped; it never passes without running the jobs.
set -uo pipefail
blocksim=$(realpath "$1") src=$(realpath "$2") work=$3
skip() { echo "SKIPPED: $*"; exit 77; }
fail() { echo "FAIL: $*"; for f in "$work"/*.log "$work"/out/*.out; do [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }; done; exit 1; }

for tool in slurmctld slurmd sbatch squeue munged; do
  command -v "$tool" >/dev/null || skip "$tool is not installed (apt-get install slurm-wlm munge; scripts/setup.sh does)"
done
[ "$(id -u)" = 0 ] || skip "starting slurmd needs root (it runs jobs as their users)"
[ -r /etc/munge/munge.key ] || skip "no /etc/munge/munge.key (the munge package creates it)"

rm -rf "$work" && mkdir -p "$work"/{state,spool,out} || fail "cannot create $work"
work=$(realpath "$work")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
}
trap cleanup EXIT

# munge: its own socket, so a munged already running elsewhere is not disturbed.
sock="$work/munge.socket"
munged --force --foreground --socket="$sock" --pid-file="$work/munged.pid" --log-file="$work/munged.log" \
       --seed-file="$work/munge.seed" >/dev/null 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
[ -S "$sock" ] || skip "munged did not start (see $work/munged.log)"

host=$(hostname -s)
cpus=$(nproc)
port=$((20000 + RANDOM % 20000))
conf="$work/slurm.conf"
cat > "$conf" <<CONF
ClusterName=blocksim-test
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"
slurmctld -D -f "$conf" >"$work/slurmctld.stdout.log" 2>&1 &
pids+=($!)
slurmd -D -f "$conf" >"$work/slurmd.stdout.log" 2>&1 &
pids+=($!)
up=
for _ in $(seq 100); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then up=1; break; fi
  sleep 0.2
done
[ -n "$up" ] || skip "the Slurm daemons did not come up in 20 s (sinfo: $(sinfo -h 2>&1 | head -1); see $work/slurmctld.log, slurmd.log)"
echo "slurm: node $host up ($cpus CPUs)"

spec="$src/sweeps/fig7_robustness_estimator45.json"
ids=$(CPUS=1 "$src/examples/slurm/submit.sh" "$spec" "$work/out" 3 "$blocksim") || fail "submit.sh failed"
echo "$ids"
merge=$(echo "$ids" | sed -n 's/.*merge job \([0-9]*\).*/\1/p')
[ -n "$merge" ] || fail "no merge job id in: $ids"
for _ in $(seq 600); do
  [ -z "$(squeue -h 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h 2>/dev/null)" ] || fail "jobs still queued after 300 s: $(squeue 2>&1)"
[ -f "$work/out/summary.csv" ] || fail "the merge job wrote no summary.csv"
grep -q '"merged_from"' "$work/out/sweep.json" || fail "sweep.json is not a merged sweep's"
"$blocksim" sweep --spec "$spec" -o "$work/local" -q || fail "local sweep failed"
cmp "$work/out/summary.csv" "$work/local/summary.csv" || fail "merged summary differs from the local one"
ls -d "$work"/out/shard-* | wc -l | grep -qx 3 || fail "expected 3 shard folders"
# The shards ran with the job's CPUs per task (CPUS=1), not a number fixed in the script.
for f in "$work"/out/shard-*/sweep.json; do
  grep -q '"jobs": 1,' "$f" || fail "$f: the shard did not take the task's 1 CPU: $(grep '"jobs"' "$f")"
done
echo "slurm: job array of 3 shards + merge job: summary equals the local sweep's ($(($(wc -l < "$work/local/summary.csv") - 1)) runs)"
