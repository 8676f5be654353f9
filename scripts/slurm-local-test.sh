#!/usr/bin/env bash
# Runs a small sweep on a real, single-node Slurm cluster on this machine and checks
# that the collected table equals the local `amr sweep` table, value by value.
#
#   scripts/slurm-local-test.sh [target/release/amr]
#
# Needs root (it installs Debian's slurm-wlm and munge, writes /etc/slurm/slurm.conf,
# starts munged, slurmctld and slurmd on localhost) and shuts the cluster down at the
# end. The sweep: the grid, lambda in {0, 0.1}, 3 seeds, both methods (12 jobs).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-$repo/target/release/amr}")
work=$(mktemp -d /tmp/amr-slurm-test.XXXXXX)
chmod 755 "$work"
cd "$repo"

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=amr-local
SlurmctldHost=$host
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmUser=root
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
MaxArraySize=10001
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
# No cgroups: proctrack/linuxproc and task/none need none (and a container may have none).
rm -f /etc/slurm/cgroup.conf

stop_cluster() {
    pkill -x slurmd 2>/dev/null || true
    pkill -x slurmctld 2>/dev/null || true
    pkill -x munged 2>/dev/null || true
}
trap stop_cluster EXIT
stop_cluster
sleep 1
if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
su -s /bin/sh munge -c "munged --force" 2>/dev/null || munged --force
slurmctld
slurmd
for _ in $(seq 30); do
    sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mixed' && break
    scontrol update nodename="$host" state=resume 2>/dev/null || true
    sleep 1
done
sinfo

# The sweep, next to a copy of grid.toml so that its base resolves.
cp scenarios/grid.toml "$work/grid.toml"
cat > "$work/slurm-test.toml" <<TOML
base = "grid.toml"
name = "slurm-test"
description = "Grid, lambda 0 and 0.1, 3 seeds, both methods: the Slurm test"
[sweep]
seeds = 3
axes = { "train.lambda" = [0.0, 0.1] }
TOML

"$bin" sweep "$work/slurm-test.toml" --out "$work/local" --quiet >/dev/null
"$bin" sweep "$work/slurm-test.toml" --out "$work/slurm" --slurm
started=$(date +%s)
sh "$work/slurm/slurm/submit.sh"
while squeue -h | grep -q .; do sleep 2; done
echo "Slurm finished the array and the collect job in $(( $(date +%s) - started )) s"
if ! cmp "$work/local/slurm-test.csv" "$work/slurm/slurm-test.csv"; then
    echo "FAIL: the collected table differs from the local one" >&2
    diff "$work/local/slurm-test.csv" "$work/slurm/slurm-test.csv" | head >&2 || true
    exit 1
fi
rows=$(($(wc -l < "$work/slurm/slurm-test.csv") - 1))
echo "PASS: the table collected from $rows Slurm rows equals the local sweep's ($work)"
