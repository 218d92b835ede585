#!/bin/bash
# A single-node Slurm on this machine, for trying examples/slurm/ (CI runs the example's test
# on it): Debian's slurm-wlm and munge, slurmctld and slurmd on localhost, one node of all its
# CPUs in one partition. Needs root. It writes /etc/munge/munge.key where it is missing and
# /etc/slurm/slurm.conf where it is missing or its own, and refuses a slurm.conf of another's
# (a real cluster's). `stop` stops the daemons `start` started, no others.
#
#   bash tools/slurm_local.sh install   # apt-get install slurm-wlm munge (about 2 minutes)
#   bash tools/slurm_local.sh start     # munged, slurmctld, slurmd; waits until the node is idle
#   bash tools/slurm_local.sh stop
set -euo pipefail

conf=/etc/slurm/slurm.conf
# The daemons `start` started, one name a line.
started=/run/musclewrap-slurm.started

install() {
    if command -v sbatch >/dev/null && command -v munged >/dev/null; then
        return 0
    fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
}

start() {
    local host
    host=$(hostname -s)
    mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge /etc/slurm \
        /var/spool/musclewrap-slurm/ctld /var/spool/musclewrap-slurm/d /var/log/slurm
    if [ ! -s /etc/munge/munge.key ]; then
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge
    chmod 0700 /etc/munge /var/lib/munge /var/log/munge
    chmod 0400 /etc/munge/munge.key
    chmod 0755 /run/munge
    if [ -s "$conf" ] && ! grep -q '^# musclewrap single-node' "$conf"; then
        echo "slurm: $conf is not this script's: a Slurm is configured here already, left alone" >&2
        return 1
    fi
    if ! pgrep -x munged >/dev/null; then
        runuser -u munge -- munged --force
        echo munged >>"$started"
    fi
    # Ours (new, or written by this script before): written afresh.
    cat >"$conf" <<CONF
# musclewrap single-node Slurm (tools/slurm_local.sh)
ClusterName=musclewrap
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
StateSaveLocation=/var/spool/musclewrap-slurm/ctld
SlurmdSpoolDir=/var/spool/musclewrap-slurm/d
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    for daemon in slurmctld slurmd; do
        if ! pgrep -x "$daemon" >/dev/null; then
            if ! "$daemon"; then
                echo "slurm: $daemon did not start:" >&2
                tail -5 "/var/log/slurm/$daemon.log" >&2 || true
                return 1
            fi
            echo "$daemon" >>"$started"
        fi
    done
    for _ in $(seq 60); do
        if sinfo -h -o %t 2>/dev/null | grep -qx idle; then
            echo "slurm: node $host idle ($(nproc) CPUs)"
            return 0
        fi
        sleep 1
    done
    echo "slurm: the node did not come up idle within 60 s: $(sinfo 2>&1 | tail -1)" >&2
    tail -5 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
    return 1
}

stop() {
    [ -f "$started" ] || return 0
    # slurmd and slurmctld before munged, which they authenticate with.
    for daemon in slurmd slurmctld munged; do
        if grep -qx "$daemon" "$started"; then
            pkill -x "$daemon" 2>/dev/null || true
            for _ in $(seq 20); do
                pgrep -x "$daemon" >/dev/null || break
                sleep 0.5
            done
        fi
    done
    rm -f "$started"
}

case ${1:-} in
    install) install ;;
    start) start ;;
    stop) stop ;;
    *) echo "usage: $0 install|start|stop" >&2; exit 2 ;;
esac
