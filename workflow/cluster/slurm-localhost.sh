#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for testing the campaign's SLURM profile
# (workflow/profiles/slurm) against a real slurmctld/slurmd, e.g. in a container.
#
#   workflow/cluster/slurm-localhost.sh start    # install if missing, configure, start
#   eval "$(workflow/cluster/slurm-localhost.sh env)"   # SLURM_CONF for sbatch/squeue/...
#   workflow/cluster/slurm-localhost.sh status   # daemons, sinfo, squeue
#   workflow/cluster/slurm-localhost.sh stop     # cancel its jobs, stop its daemons
#
# Needs root (it runs munged, slurmctld and slurmd as root, started directly: no systemd)
# and, when the daemons are missing, apt (Debian bookworm: slurm-wlm 22.05, munge).
# Everything it writes is under $SLURM_LOCALHOST_DIR (default /tmp/slurm-localhost):
#   etc/slurm.conf  munge/ (key, socket, pid, log)  state/ spool/  log/ (slurmctld.log,
#   slurmd.log, jobcomp.log: one line per finished job with its JobState)  run/ (pid files)
# Outside it, only /etc/slurm/slurm.conf: a symlink to $DIR/etc/slurm.conf while the
# cluster runs (removed by `stop`), because Snakemake's slurm-jobstep plugin drops
# SLURM_CONF from the environment of the `srun` it runs inside each job, so srun must
# find the configuration at its default path; `start` refuses to replace a real
# /etc/slurm/slurm.conf. Clients outside jobs may use SLURM_CONF (`env` prints it).
# `stop` kills exactly the daemons whose pid files `start` wrote.
#
# The cluster: one node `localhost` (CPUs = nproc, RealMemory = 80 % of MemTotal), one
# partition `debug` (default, no time limit), cons_tres with CR_Core_Memory, no cgroups
# (proctrack/linuxproc, task/none), no slurmdbd: accounting_storage/none, so `sacct`
# does not work; finished jobs are kept by slurmctld for MinJobAge = 3600 s (squeue
# shows them, the Snakemake plugin's `status_command: squeue` works) and logged by
# jobcomp/filetxt in log/jobcomp.log.
#
# Environment: SLURM_LOCALHOST_DIR, SLURM_LOCALHOST_CPUS (default nproc),
# SLURM_LOCALHOST_MEM_MB (default 80 % of MemTotal), SLURM_LOCALHOST_PORT (slurmctld,
# default 6817; slurmd gets PORT+1), SLURM_LOCALHOST_TIMEOUT (seconds to wait for the
# node to come up, default 60).
set -euo pipefail

DIR=${SLURM_LOCALHOST_DIR:-/tmp/slurm-localhost}
CONF=$DIR/etc/slurm.conf
PORT=${SLURM_LOCALHOST_PORT:-6817}
TIMEOUT=${SLURM_LOCALHOST_TIMEOUT:-60}
MUNGE_SOCKET=$DIR/munge/munge.socket.2
ETC_CONF=/etc/slurm/slurm.conf
# daemon name -> pid file (slurm's are named in slurm.conf, munged's on its command line)
declare -A PIDFILE=([munged]=$DIR/run/munged.pid [slurmctld]=$DIR/run/slurmctld.pid
                    [slurmd]=$DIR/run/slurmd.pid)
export SLURM_CONF=$CONF

say() { echo "slurm-localhost: $*" >&2; }
die() { say "error: $*"; exit 1; }

running() {  # running DAEMON: its pid file names a live process of that name
    local f=${PIDFILE[$1]} pid
    [[ -s $f ]] || return 1
    pid=$(<"$f")
    [[ $pid =~ ^[0-9]+$ ]] && [[ -r /proc/$pid/comm ]] && [[ $(</proc/"$pid"/comm) == "$1" ]] \
        && [[ $(awk '{print $3}' /proc/"$pid"/stat 2>/dev/null) != Z ]]  # not a zombie
}

install_packages() {
    if command -v munged >/dev/null && command -v slurmctld >/dev/null \
        && command -v slurmd >/dev/null && command -v sbatch >/dev/null; then
        return
    fi
    command -v apt-get >/dev/null || die "slurm/munge missing and no apt-get to install them"
    say "installing slurm-wlm and munge with apt"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
}

write_conf() {
    local cpus mem
    cpus=${SLURM_LOCALHOST_CPUS:-$(nproc)}
    mem=${SLURM_LOCALHOST_MEM_MB:-$(awk '/^MemTotal:/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)}
    cat >"$CONF" <<EOF
# written by workflow/cluster/slurm-localhost.sh; rewritten on every start
ClusterName=localhost
SlurmctldHost=localhost
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=${PIDFILE[slurmctld]}
SlurmdPidFile=${PIDFILE[slurmd]}
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# containers: no cgroups, no systemd
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SlurmdParameters=config_overrides
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=1000
ReturnToService=2
# a job over its time limit gets SIGTERM, then SIGKILL KillWait seconds later
KillWait=10
OverTimeLimit=0
InactiveLimit=0
# no slurmdbd: finished jobs stay in squeue for an hour, and are logged here
MinJobAge=3600
JobAcctGatherType=jobacct_gather/linux
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.log
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

link_conf() {  # /etc/slurm/slurm.conf -> $CONF (see the header)
    if [[ -L $ETC_CONF && $(readlink "$ETC_CONF") == "$CONF" ]]; then
        return
    fi
    [[ ! -e $ETC_CONF && ! -L $ETC_CONF ]] \
        || die "$ETC_CONF exists (another cluster's configuration?); not replacing it"
    mkdir -p "$(dirname "$ETC_CONF")"
    ln -s "$CONF" "$ETC_CONF"
}

unlink_conf() {  # only our own link
    if [[ -L $ETC_CONF && $(readlink "$ETC_CONF") == "$CONF" ]]; then
        rm -f "$ETC_CONF"
    fi
}

node_state() { sinfo -h -N -n localhost -o %t 2>/dev/null | head -n1; }

start() {
    [[ $(id -u) -eq 0 ]] || die "must run as root (starts munged, slurmctld, slurmd)"
    if running munged && running slurmctld && running slurmd; then
        link_conf
        say "already running (SLURM_CONF=$CONF)"
        return
    fi
    for d in munged slurmctld slurmd; do
        ! running "$d" || die "$d is running but not all daemons are; run '$0 stop' first"
    done
    install_packages
    mkdir -p "$DIR"/{etc,munge,state,spool,log,run}
    chmod 700 "$DIR/munge"
    write_conf
    link_conf

    if [[ ! -s $DIR/munge/munge.key ]]; then
        mungekey --create --keyfile="$DIR/munge/munge.key"
    fi
    chmod 600 "$DIR/munge/munge.key"
    # --force: munged refuses some container layouts (e.g. a world-writable /tmp parent)
    munged --force --socket="$MUNGE_SOCKET" --key-file="$DIR/munge/munge.key" \
        --pid-file="${PIDFILE[munged]}" --log-file="$DIR/munge/munged.log" \
        --seed-file="$DIR/munge/munged.seed"
    for _ in $(seq 50); do [[ -S $MUNGE_SOCKET ]] && break; sleep 0.1; done
    [[ -S $MUNGE_SOCKET ]] || die "munged did not start; see $DIR/munge/munged.log"

    # -c: a fresh controller (no jobs or node states from an earlier start)
    slurmctld -c -f "$CONF" || die "slurmctld did not start; see $DIR/log/slurmctld.log"
    slurmd -f "$CONF" -N localhost || die "slurmd did not start; see $DIR/log/slurmd.log"

    local state="" waited=0
    while ((waited < TIMEOUT)); do
        state=$(node_state || true)
        case $state in
            idle | mix | alloc) break ;;
            down* | drain*) scontrol update nodename=localhost state=resume 2>/dev/null || true ;;
        esac
        sleep 1
        waited=$((waited + 1))
    done
    case $state in
        idle | mix | alloc) ;;
        *) die "node localhost is '${state:-not listed}' after ${TIMEOUT}s; see $DIR/log/" ;;
    esac
    say "up: node localhost $state (SLURM_CONF=$CONF)"
}

stop_daemon() {  # stop_daemon NAME: TERM, then KILL after 10 s, the pid in its pid file
    local name=$1 pid
    if ! running "$name"; then
        rm -f "${PIDFILE[$name]}"
        return
    fi
    pid=$(<"${PIDFILE[$name]}")
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do running "$name" || break; sleep 0.1; done
    if running "$name"; then
        say "$name ($pid) did not stop on TERM: KILL"
        kill -KILL "$pid" 2>/dev/null || true
        sleep 0.5
    fi
    rm -f "${PIDFILE[$name]}"
    say "stopped $name ($pid)"
}

stop() {
    if running slurmctld; then
        # jobs of this cluster only (its own controller): their slurmstepd exit with them
        local ids
        ids=$(squeue -h -o %i -t PENDING,RUNNING,SUSPENDED,COMPLETING 2>/dev/null || true)
        if [[ -n $ids ]]; then
            say "cancelling jobs: $(echo "$ids" | tr '\n' ' ')"
            # shellcheck disable=SC2086
            scancel $ids 2>/dev/null || true
            for _ in $(seq 30); do
                [[ -z $(squeue -h -o %i -t PENDING,RUNNING,SUSPENDED,COMPLETING \
                          2>/dev/null || true) ]] && break
                sleep 1
            done
        fi
    fi
    stop_daemon slurmd
    stop_daemon slurmctld
    stop_daemon munged
    unlink_conf
}

status() {
    local rc=0 d
    for d in munged slurmctld slurmd; do
        if running "$d"; then
            echo "$d: running (pid $(<"${PIDFILE[$d]}"))"
        else
            echo "$d: not running"
            rc=3
        fi
    done
    if running slurmctld; then
        [[ -L $ETC_CONF && $(readlink "$ETC_CONF") == "$CONF" ]] \
            && echo "$ETC_CONF -> $CONF" || echo "warning: $ETC_CONF is not a link to $CONF"
        sinfo -N -l || true
        squeue -t all || true
    fi
    return $rc
}

case ${1:-} in
    start) start ;;
    stop) stop ;;
    status) status ;;
    env) echo "export SLURM_CONF=$CONF" ;;
    *) echo "usage: $0 {start|stop|status|env}" >&2; exit 2 ;;
esac
