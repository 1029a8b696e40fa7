#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for tests: `one-node.sh start DIR` writes DIR/slurm.conf
# (state, spool, logs and pid files under DIR), starts munged if it is not running, slurmctld and
# slurmd, and waits until the node is idle; `one-node.sh stop DIR` stops them. Needs root and
# Debian's slurm-wlm and munge. Clients find the cluster through SLURM_CONF=DIR/slurm.conf.
# The job-completion log DIR/jobcomp.log records every finished job (array tasks included): sacct
# would need slurmdbd, which a one-node test bed does without.
set -euo pipefail
cmd=${1:?usage: one-node.sh start|stop DIR}
DIR=$(mkdir -p "${2:?usage: one-node.sh start|stop DIR}" && cd "$2" && pwd)
CPUS=${SLURM_TEST_CPUS:-$(nproc)}
HOST=$(hostname -s)

stop() {
  for d in slurmd slurmctld; do
    if [ -f "$DIR/$d.pid" ]; then
      kill "$(cat "$DIR/$d.pid")" 2>/dev/null || true
    fi
  done
  for d in slurmd slurmctld; do
    for _ in $(seq 50); do
      [ -f "$DIR/$d.pid" ] && kill -0 "$(cat "$DIR/$d.pid")" 2>/dev/null || break
      sleep 0.1
    done
    rm -f "$DIR/$d.pid"
  done
}

if [ "$cmd" = stop ]; then stop; exit 0; fi
[ "$cmd" = start ] || { echo "one-node.sh: unknown command '$cmd' (start or stop)" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "one-node.sh: needs root (slurmd runs jobs as their user)" >&2; exit 1; }
command -v slurmctld >/dev/null || { echo "one-node.sh: slurmctld not found (apt-get install slurm-wlm munge)" >&2; exit 1; }

# munge: the key Debian's package made (or a new one), and the daemon.
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  chown munge:munge /etc/munge/munge.key
  chmod 400 /etc/munge/munge.key
fi
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
if ! pgrep -x munged >/dev/null; then
  su -s /bin/sh munge -c /usr/sbin/munged
fi

stop
mkdir -p "$DIR/state" "$DIR/spool"
MEM=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
cat > "$DIR/slurm.conf" <<CONF
ClusterName=parallax-test
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/jobcomp.log
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldPort=${SLURM_TEST_PORT:-6817}
SlurmdPort=$(( ${SLURM_TEST_PORT:-6817} + 1 ))
ReturnToService=2
MinJobAge=300
KillWait=5
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
MessageTimeout=20
DefMemPerCPU=1000
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=main Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$DIR/slurm.conf
slurmctld -c -f "$SLURM_CONF"
slurmd -c -f "$SLURM_CONF"
for _ in $(seq 100); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qx idle; then
    echo "one-node.sh: node $HOST idle ($CPUS CPUs, $MEM MB); export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 0.3
done
echo "one-node.sh: the node did not come up; logs:" >&2
tail -20 "$DIR/slurmctld.log" "$DIR/slurmd.log" >&2 || true
stop
exit 1
