#!/usr/bin/env bash
# Issue 18, "beyond one machine": a sweep run as a Slurm job array of shards must merge into
# files byte-identical to the unsharded sweep.
#
# Starts a private single-node Slurm (munged, slurmctld, slurmd; config and state in a temp
# dir, nothing in /etc is changed), submits `smc sweep --shard K/N` as `sbatch --array=0-(N-1)
# --wait`, merges the shards with `smc merge`, runs the same sweep unsharded and compares
# runs.csv, summary.json and sweep.json with cmp. Every wait has a timeout and every daemon
# this script started is stopped by its pid on exit.
#
# Usage: .ci/slurm-sweep.sh SMC_BINARY
# Exit 0: identical (or skipped, with a message, when Slurm/munge are not installed or cannot
# start here); 1: a difference or a failed job.
set -uo pipefail
smc=$(realpath "$1")
repo=$(cd "$(dirname "$0")/.." && pwd)
scenario="$repo/examples/scenarios/duffing-sweep.toml"
runs=12 shards=3 seed=2026 t_final=1

skip() { echo "SKIPPED: $*"; exit 0; }
for b in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$b" >/dev/null || skip "$b not installed (apt-get install slurm-wlm munge)"
done
[[ $(id -u) == 0 ]] || skip "needs root to start slurmd"

work=$(mktemp -d /tmp/smc-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  for p in "${pids[@]}"; do [[ -n $p ]] && kill "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do  # up to 10 s each to exit, then SIGKILL
    for _ in $(seq 100); do [[ -n $p ]] && kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    [[ -n $p ]] && kill -9 "$p" 2>/dev/null
  done
  rm -rf "$work"
}
trap cleanup EXIT

# munge: a private key and socket.
mkdir -p "$work/munge" && chown munge: "$work/munge" 2>/dev/null || skip "no munge user"
chmod 711 "$work/munge"
dd if=/dev/urandom of="$work/munge/key" bs=1024 count=1 status=none
chown munge: "$work/munge/key" && chmod 400 "$work/munge/key"
sock="$work/munge/munge.socket"
runuser -u munge -- munged --key-file="$work/munge/key" --socket="$sock" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/seed" || skip "munged does not start here"
for _ in $(seq 50); do [[ -s $work/munge/munged.pid ]] && break; sleep 0.1; done
pids+=("$(cat "$work/munge/munged.pid")")

host=$(hostname -s)
cpus=$(nproc)
mkdir -p "$work/state" "$work/spool" "$work/out" "$work/logs"
cat >"$work/slurm.conf" <<CONF
ClusterName=smc-ci
SlurmctldHost=$host
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=30 State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -i || skip "slurmctld does not start here (see its log)"
slurmd || skip "slurmd does not start here"
for _ in $(seq 100); do
  [[ -s $work/slurmctld.pid && -s $work/slurmd.pid ]] && break; sleep 0.1
done
pids+=("$(cat "$work/slurmctld.pid" 2>/dev/null)" "$(cat "$work/slurmd.pid" 2>/dev/null)")
ok=
for _ in $(seq 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then ok=1; break; fi
  sleep 1
done
[[ -n $ok ]] || { tail -n 20 "$work/slurmctld.log" "$work/slurmd.log"; skip "node not idle after 60 s"; }
echo "single-node Slurm up: $(sinfo -h -o '%P %D %T %c')"

# The job script, as documented in docs/batch.md (one array task = one shard).
cat >"$work/sweep.sbatch" <<JOB
#!/bin/bash
#SBATCH --job-name=smc-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=$work/logs/shard-%a.log
set -euo pipefail
RAYON_NUM_THREADS=\$SLURM_CPUS_PER_TASK "$smc" sweep "$scenario" --runs $runs --seed $seed \
  --t-final $t_final --shard \$SLURM_ARRAY_TASK_ID/\$SLURM_ARRAY_TASK_COUNT \
  --out "$work/out/shard-\$SLURM_ARRAY_TASK_ID" --quiet --no-figures
JOB
if ! timeout 300 sbatch --wait --array=0-$((shards - 1)) "$work/sweep.sbatch"; then
  echo "FAILED: the job array did not complete"
  tail -n 20 "$work"/logs/*.log "$work/slurmctld.log"
  exit 1
fi
timeout 120 "$smc" merge "$work"/out/shard-* --out "$work/merged" --quiet --no-figures || exit 1
RAYON_NUM_THREADS=2 timeout 300 "$smc" sweep "$scenario" --runs $runs --seed $seed \
  --t-final $t_final --out "$work/single" --quiet --no-figures || exit 1
fail=0
for f in runs.csv summary.json sweep.json; do
  if cmp "$work/merged/$f" "$work/single/$f"; then echo "identical: $f"; else fail=1; fi
done
[[ $fail == 0 ]] && echo "Slurm job array of $shards shards merged == unsharded sweep ($runs runs)"
exit $fail
