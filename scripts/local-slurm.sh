#!/usr/bin/env bash
# A throw-away one-node Slurm cluster on this machine, for the end-to-end test of
# `brittle slurm` (tests/slurm.rs).
#
#   scripts/local-slurm.sh up DIR     install slurm-wlm and munge if missing (Debian), write a
#                                     munge key and slurm.conf under DIR, start munged,
#                                     slurmctld and slurmd, wait for the node; prints the
#                                     SLURM_CONF to export
#   scripts/local-slurm.sh down DIR   stop the daemons this script started (their pids are in DIR)
#
# Everything lives under DIR: munge's own key and socket (its directory mode 755, or munged
# refuses it), the state and spool folders, the logs. Nothing system-wide is touched beyond the
# packages.
set -euo pipefail

action=${1:?usage: local-slurm.sh up|down DIR}
state=$(realpath -m "${2:?usage: local-slurm.sh up|down DIR}")

down() {
    local name
    for name in slurmd slurmctld munged; do
        if [[ -f "$state/pids/$name" ]]; then
            kill "$(cat "$state/pids/$name")" 2>/dev/null || true
            rm -f "$state/pids/$name"
        fi
    done
}

wait_for() { # seconds, then a command that succeeds when ready
    local tries=$(( $1 * 10 )); shift
    for _ in $(seq "$tries"); do "$@" >/dev/null 2>&1 && return 0; sleep 0.1; done
    return 1
}

up() {
    if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
    fi
    mkdir -p "$state"/{auth,ctld,spool,logs,pids}
    chmod 755 "$state" "$state/auth"
    local key="$state/auth/munge.key" socket="$state/auth/munge.sock"
    [[ -f "$key" ]] || mungekey --create --keyfile="$key" --force
    chmod 600 "$key"
    munged --foreground --force --key-file="$key" --socket="$socket" \
        --pid-file="$state/auth/munged.pid" --seed-file="$state/auth/seed" \
        --log-file="$state/logs/munged.log" >/dev/null 2>&1 &
    echo $! >"$state/pids/munged"
    wait_for 5 test -S "$socket" || { echo "munged did not start; see $state/logs" >&2; down; exit 1; }

    local host cpus mem_mb
    host=$(hostname -s)
    cpus=$(nproc)
    mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
    cat >"$state/slurm.conf" <<CONF
ClusterName=brittle-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16917
SlurmdPort=16918
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/pids/slurmctld.daemon
SlurmdPidFile=$state/pids/slurmd.daemon
SlurmctldLogFile=$state/logs/slurmctld.log
SlurmdLogFile=$state/logs/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$state/slurm.conf"
    slurmctld -D -f "$SLURM_CONF" >"$state/logs/slurmctld.out" 2>&1 &
    echo $! >"$state/pids/slurmctld"
    slurmd -D -f "$SLURM_CONF" >"$state/logs/slurmd.out" 2>&1 &
    echo $! >"$state/pids/slurmd"
    if ! wait_for 60 sh -c 'sinfo -h -o %T | grep -q idle'; then
        echo "the Slurm node did not become idle; see $state/logs" >&2
        down
        exit 1
    fi
    echo "SLURM_CONF=$SLURM_CONF"
}

case "$action" in
    up) up ;;
    down) down ;;
    *) echo "usage: local-slurm.sh up|down DIR" >&2; exit 2 ;;
esac
