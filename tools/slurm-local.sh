#!/usr/bin/env bash
# Prove the SLURM profile on this machine: install Debian's slurm-wlm and munge, start a
# single-node cluster bound to 127.0.0.1 only, run the smoke config through
# workflow/profiles/slurm into WORKDIR, then stop exactly the daemons this script started.
#
#   tools/slurm-local.sh [WORKDIR]      (root; default WORKDIR: a new temporary directory)
#
# SLURM's state, logs and pid files live in WORKDIR/.slurm. The config must be at the default
# /etc/slurm/slurm.conf (the SLURM executor plugin drops SLURM_CONF inside jobs): the script
# writes it there only if there is none or it is one of its own (marked), and removes it at
# the end.
set -euo pipefail

repo="$(cd "$(dirname "$0")/.." && pwd)"
workdir="${1:-$(mktemp -d -t biaxial-slurm.XXXXXX)}"
mkdir -p "$workdir"
workdir="$(cd "$workdir" && pwd)"
state="$workdir/.slurm"
mkdir -p "$state/spool" "$state/state" "$state/log"

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "installing slurm-wlm and munge (apt-get)"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >"$state/log/apt.log" 2>&1; then
        apt-get update -q >>"$state/log/apt.log" 2>&1
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >>"$state/log/apt.log" 2>&1
    fi
fi

conf=/etc/slurm/slurm.conf
marker="# written by biaxial tools/slurm-local.sh"
if [[ -e "$conf" ]] && ! grep -qxF "$marker" "$conf"; then
    echo "$conf exists and is not ours: refusing to replace it (this script is for a machine without SLURM)" >&2
    exit 1
fi

started_pids=()
stop_started() {
    # Stop only what this script started, newest first.
    local i
    for ((i = ${#started_pids[@]} - 1; i >= 0; i--)); do
        kill "${started_pids[i]}" 2>/dev/null || true
    done
    for ((i = ${#started_pids[@]} - 1; i >= 0; i--)); do
        for _ in $(seq 50); do kill -0 "${started_pids[i]}" 2>/dev/null || break; sleep 0.1; done
    done
    if [[ -e "$conf" ]] && grep -qxF "$marker" "$conf"; then rm -f "$conf"; fi
}
trap stop_started EXIT

wait_for_pidfile() {  # wait_for_pidfile FILE NAME -> prints the pid
    for _ in $(seq 100); do
        if [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; then cat "$1"; return 0; fi
        sleep 0.1
    done
    echo "$2 did not start; see $state/log" >&2
    return 1
}

# munge: use a running munged if there is one, else start our own (as user munge, with the
# package's default socket, pid file and log).
if ! munge -n >/dev/null 2>&1; then
    install -d -o munge -g munge -m 0755 /run/munge
    rm -f /run/munge/munged.pid
    runuser -u munge -- munged
    started_pids+=("$(wait_for_pidfile /run/munge/munged.pid munged)")
fi

cpus="$(nproc)"
mem_mb="$(awk '/MemAvailable/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)"
mkdir -p /etc/slurm
cat >"$conf" <<CONF
$marker
ClusterName=biaxial-local
SlurmctldHost=localhost(127.0.0.1)
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/state
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -i
started_pids+=("$(wait_for_pidfile "$state/slurmctld.pid" slurmctld)")
slurmd -N localhost
started_pids+=("$(wait_for_pidfile "$state/slurmd.pid" slurmd)")
for _ in $(seq 100); do
    sinfo -h -o %T 2>/dev/null | grep -q -E '^(idle|mixed|allocated)' && break
    sleep 0.2
done
sinfo

echo "running the smoke config through workflow/profiles/slurm in $workdir"
start=$(date +%s)
status=0
snakemake -s "$repo/Snakefile" -d "$workdir" --configfile "$repo/config/smoke.yaml" \
    --workflow-profile "$repo/workflow/profiles/slurm" || status=$?
echo "slurm smoke workflow: exit $status after $(( $(date +%s) - start )) s (results in $workdir/results)"
exit "$status"
