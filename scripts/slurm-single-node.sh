#!/usr/bin/env bash
# A single-node Slurm cluster for CI and local tests (Debian's slurm-wlm and
# munge): this machine is the controller and the only compute node, with all
# its CPUs in one partition "ci". Nothing under /etc/slurm is touched: the
# configuration lives in the state directory and clients find it through
# SLURM_CONF (printed by `start` and `env`).
#
#   bash scripts/slurm-single-node.sh install   # apt-get the packages (as root)
#   bash scripts/slurm-single-node.sh start     # install if needed, configure, start, wait until idle
#   bash scripts/slurm-single-node.sh status
#   bash scripts/slurm-single-node.sh stop      # stops the daemons this script started
#   eval "$(bash scripts/slurm-single-node.sh env)"
#
# State: $DIFFEOCERT_SLURM_STATE (default /var/tmp/diffeocert-slurm). Exit
# codes: 0 ok, 1 a daemon did not start or the node did not become idle
# (the logs are printed), 64 bad usage, 69 the packages are missing and
# cannot be installed (not root).
set -euo pipefail

state=${DIFFEOCERT_SLURM_STATE:-/var/tmp/diffeocert-slurm}
conf=$state/slurm.conf
packages=(slurmctld slurmd slurm-client munge)

log() { echo "slurm-single-node: $*" >&2; }

have_packages() {
  local p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || return 1
  done
}

install_packages() {
  have_packages && return 0
  if [ "$(id -u)" -ne 0 ]; then
    log "needs ${packages[*]} (run as root to install them)"
    exit 69
  fi
  log "installing ${packages[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
}

pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

write_config() {
  local host node
  host=$(hostname -s)
  # slurmd -C prints this machine's node line (CPUs, sockets, cores, memory).
  node=$(slurmd -C 2>/dev/null | grep '^NodeName=' | sed 's/ UpTime=.*//')
  [ -n "$node" ] || node="NodeName=$host CPUs=$(nproc)"
  mkdir -p "$state"/{ctld,d,log,run}
  cat > "$conf" <<EOF
# Written by diffeocert scripts/slurm-single-node.sh: one node, no accounting.
ClusterName=diffeocert-ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/run/slurmctld.pid
SlurmdPidFile=$state/run/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=10
$node State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

show_logs() {
  local f
  for f in "$state"/log/*.log; do
    [ -f "$f" ] || continue
    log "---- $f (last lines)"
    tail -n 20 "$f" >&2
  done
}

start() {
  install_packages
  if [ "$(id -u)" -ne 0 ]; then
    log "start needs root (slurmd runs jobs as their users)"
    exit 69
  fi
  write_config
  export SLURM_CONF=$conf
  # munge: the authentication daemon both Slurm daemons and clients use.
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    [ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; }
    runuser -u munge -- /usr/sbin/munged --pid-file="$state/run/munged.pid" 2>/dev/null ||
      /usr/sbin/munged --force --pid-file="$state/run/munged.pid"
    for _ in $(seq 1 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
    munge -n | unmunge >/dev/null 2>&1 || { log "munged did not start"; exit 1; }
  fi
  pid_alive "$state/run/slurmctld.pid" || /usr/sbin/slurmctld -f "$conf" || { show_logs; exit 1; }
  pid_alive "$state/run/slurmd.pid" || /usr/sbin/slurmd -f "$conf" || { show_logs; exit 1; }
  local s=""
  for _ in $(seq 1 60); do
    s=$(sinfo -h -o '%T' 2>/dev/null | head -n 1 || true)
    case "$s" in idle*|mixed*|allocated*) break ;; esac
    sleep 0.5
  done
  case "$s" in
    idle*|mixed*|allocated*) log "up: partition ci on $(hostname -s) ($s); export SLURM_CONF=$conf" ;;
    *) log "the node did not become idle (state '${s:-none}')"; show_logs; exit 1 ;;
  esac
}

stop() {
  local f
  for f in slurmd slurmctld munged; do
    if pid_alive "$state/run/$f.pid"; then
      kill "$(cat "$state/run/$f.pid")" 2>/dev/null || true
      log "stopped $f"
    fi
  done
}

case "${1:-start}" in
  install) install_packages ;;
  start) start ;;
  stop) stop ;;
  status) SLURM_CONF=$conf sinfo 2>&1 || exit 1 ;;
  env) echo "export SLURM_CONF=$conf" ;;
  *) log "usage: $0 install|start|stop|status|env"; exit 64 ;;
esac
