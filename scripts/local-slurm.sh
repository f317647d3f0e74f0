#!/usr/bin/env bash
# A one-node Slurm cluster on localhost for wvb's integration tests.
#   scripts/local-slurm.sh start   install slurm-wlm and munge if missing, configure, start daemons
#   scripts/local-slurm.sh stop    stop the daemons by their pid files and purge the state
#   scripts/local-slurm.sh status  print sinfo
# State (config, spool, logs, pid files) lives in $WVB_SLURM_DIR (default /tmp/wvb-slurm).
# Needs root (package installation, munge user). Usage of the cluster: docs/campaign.md (Slurm).
set -euo pipefail
DIR="${WVB_SLURM_DIR:-/tmp/wvb-slurm}"
CONF="$DIR/slurm.conf"

need_root() {
  if [ "$(id -u)" != 0 ]; then
    echo "local-slurm: must run as root (installs packages and starts munged as user munge)" >&2
    exit 1
  fi
}

install_packages() {
  if command -v slurmctld >/dev/null && command -v munged >/dev/null; then return; fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get -o DPkg::Lock::Timeout=300 update -qq
  apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
}

alive() { # pid file → running and not a zombie
  local f="$1"
  [ -f "$f" ] || return 1
  local pid; pid=$(cat "$f")
  [ -r "/proc/$pid/stat" ] || return 1
  local state; state=$(awk '{print $3}' "/proc/$pid/stat")
  [ "$state" != Z ]
}

stop_pid() {
  local f="$1"
  if alive "$f"; then
    local pid; pid=$(cat "$f")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do alive "$f" || break; sleep 0.1; done
    alive "$f" && kill -9 "$pid" 2>/dev/null || true
  fi
  rm -f "$f"
}

start() {
  need_root
  install_packages
  stop_quiet
  rm -rf "$DIR"
  mkdir -p "$DIR"/{state,spool,log}
  chmod 755 "$DIR"
  install -d -o munge -g munge -m 0755 /run/munge
  [ -f /etc/munge/munge.key ] || { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key; }
  # one munged per machine: reuse a running one, else start ours (pid file in the state dir)
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    runuser -u munge -- /usr/sbin/munged --pid-file="$DIR/munged.pid"
  fi
  local cpus mem
  cpus=$(nproc)
  mem=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -1)
  mem=$(( ${mem:-1024} * 9 / 10 ))
  cat > "$CONF" <<CONF
ClusterName=wvb-local
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
MinJobAge=5
ReturnToService=2
MailProg=/bin/true
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
  slurmctld -f "$CONF"
  slurmd -f "$CONF" -N localhost
  sleep 0.5
  for d in slurmctld slurmd; do
    if ! alive "$DIR/$d.pid"; then
      echo "local-slurm: $d did not start (port in use by another cluster?); log: $DIR/log/$d.log" >&2
      tail -5 "$DIR/log/$d.log" >&2 || true
      exit 1
    fi
  done
  for _ in $(seq 100); do
    if SLURM_CONF="$CONF" sinfo -h -o %t 2>/dev/null | grep -q -E '^(idle|mix|alloc)'; then
      echo "local-slurm: cluster up (SLURM_CONF=$CONF)"
      return
    fi
    sleep 0.2
  done
  echo "local-slurm: the node did not become idle; logs in $DIR/log" >&2
  SLURM_CONF="$CONF" sinfo >&2 || true
  exit 1
}

stop_quiet() {
  stop_pid "$DIR/slurmd.pid"
  stop_pid "$DIR/slurmctld.pid"
  stop_pid "$DIR/munged.pid"
}

case "${1:-}" in
  start) start ;;
  stop) stop_quiet; rm -rf "$DIR"; echo "local-slurm: stopped" ;;
  status) SLURM_CONF="$CONF" sinfo ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
