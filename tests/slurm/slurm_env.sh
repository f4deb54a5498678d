# Sourced by the Slurm test scripts (POSIX sh): starts and stops a private
# single-node Slurm (munged, slurmctld, slurmd) whose configuration, state,
# sockets, pid files and logs all live in $SLURM_TEST_DIR. Nothing under /etc
# is touched; the client commands find the cluster through $SLURM_CONF.
#
#   SLURM_TEST_DIR=$(mktemp -d) ; . tests/slurm/slurm_env.sh
#   slurm_start        # writes slurm.conf, starts the daemons, waits for "idle"
#   ...sbatch...
#   slurm_stop         # kills exactly the daemons slurm_start started
#
# Ports: SLURM_TEST_CTLD_PORT / SLURM_TEST_SLURMD_PORT (defaults 16817/16818,
# away from the standard 6817/6818 so a real installation is not disturbed).

slurm_log() { printf '[slurm-env] %s\n' "$*" >&2; }

# Prints the log files of the daemons (called on failures).
slurm_dump_logs() {
  for f in "$SLURM_TEST_DIR"/log/*.log; do
    [ -f "$f" ] || continue
    printf '==== %s (last 40 lines)\n' "$f" >&2
    tail -n 40 "$f" >&2
  done
}

slurm_write_conf() {
  node=$(hostname -s)
  # RealMemory must not exceed what slurmd detects, or the node is drained as
  # "Low RealMemory"; use 90% of the total that free reports, in MiB.
  mem_total=$(free -m | awk '/^Mem:/ {print $2}')
  real_mem=$((mem_total * 9 / 10))
  cpus=$(nproc)
  user=$(id -un)
  d=$SLURM_TEST_DIR
  cat >"$d/slurm.conf" <<CONF
# Written by tests/slurm/slurm_env.sh for a private single-node test cluster.
ClusterName=projmarktest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=${SLURM_TEST_CTLD_PORT:-16817}
SlurmdPort=${SLURM_TEST_SLURMD_PORT:-16818}
SlurmUser=$user
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire also sets how long a requeued job waits before it may start
# again (default 120 s); keep it short for the test.
AuthInfo=socket=$d/munge/munge.socket,cred_expire=10
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/run/slurmctld.pid
SlurmdPidFile=$d/run/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups in a container-like sandbox: track processes through /proc.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
# Fast turnaround for a test cluster.
SchedulerParameters=sched_interval=2
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$real_mem State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  # Slurm's daemons also look for a cgroup.conf only when cgroup plugins are
  # used; none are configured here.
}

slurm_start() {
  d=$SLURM_TEST_DIR
  mkdir -p "$d/munge-key" "$d/munge" "$d/state" "$d/spool" "$d/run" "$d/log"
  # munged refuses a key directory that others may read and a socket directory
  # that others may write; the socket's directory must be searchable by all.
  chmod 700 "$d/munge-key"
  chmod 755 "$d" "$d/munge" "$d/state" "$d/spool" "$d/run" "$d/log"
  export SLURM_CONF="$d/slurm.conf"
  slurm_write_conf

  slurm_log "creating a munge key and starting munged"
  dd if=/dev/urandom of="$d/munge-key/munge.key" bs=1024 count=1 2>/dev/null
  chmod 400 "$d/munge-key/munge.key"
  munged --key-file="$d/munge-key/munge.key" --socket="$d/munge/munge.socket" \
    --pid-file="$d/run/munged.pid" --log-file="$d/log/munged.log" \
    --seed-file="$d/munge-key/munged.seed" --force ||
    { slurm_log "munged failed to start"; slurm_dump_logs; return 1; }
  # Check authentication end to end before Slurm relies on it.
  if ! munge -S "$d/munge/munge.socket" -n | unmunge -S "$d/munge/munge.socket" >/dev/null; then
    slurm_log "munge round trip failed"; slurm_dump_logs; return 1
  fi

  slurm_log "starting slurmctld"
  slurmctld -c -f "$SLURM_CONF" ||
    { slurm_log "slurmctld failed to start"; slurm_dump_logs; return 1; }
  slurm_log "starting slurmd"
  slurmd -f "$SLURM_CONF" ||
    { slurm_log "slurmd failed to start"; slurm_dump_logs; return 1; }
  slurm_wait_idle 90
}

# Waits until sinfo shows the node idle (or mixed/allocated once jobs run).
slurm_wait_idle() {
  limit=$1
  t=0
  while [ "$t" -lt "$limit" ]; do
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n 1)
    case "$state" in
      idle*|mixed*|allocated*) slurm_log "node is $state after ${t}s"; return 0 ;;
      drain*|down*|fail*)
        # ReturnToService=2 should bring it back; make it explicit for a fresh state.
        scontrol update NodeName="$(hostname -s)" State=RESUME >/dev/null 2>&1 || true ;;
    esac
    sleep 1
    t=$((t + 1))
  done
  slurm_log "node not idle after ${limit}s (state: ${state:-none})"
  sinfo -N -l >&2 || true
  slurm_dump_logs
  return 1
}

# Kills one daemon by the pid in its pid file and waits for it to exit.
slurm_kill_pidfile() {
  pidfile=$1
  [ -f "$pidfile" ] || return 0
  pid=$(cat "$pidfile" 2>/dev/null || true)
  [ -n "$pid" ] || return 0
  kill "$pid" 2>/dev/null || return 0
  i=0
  while kill -0 "$pid" 2>/dev/null && [ "$i" -lt 20 ]; do
    sleep 0.5
    i=$((i + 1))
  done
  kill -9 "$pid" 2>/dev/null || true
  rm -f "$pidfile"
}

slurm_stop() {
  d=$SLURM_TEST_DIR
  [ -d "$d/run" ] || return 0
  slurm_log "stopping slurmd, slurmctld, munged"
  # Jobs first, so that no slurmstepd outlives its slurmd.
  scancel --quiet --full --user="$(id -un)" 2>/dev/null || true
  slurm_kill_pidfile "$d/run/slurmd.pid"
  slurm_kill_pidfile "$d/run/slurmctld.pid"
  slurm_kill_pidfile "$d/run/munged.pid"
}
