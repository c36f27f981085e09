#!/usr/bin/env bash
# A one-node Slurm cluster in a folder of its own, for as long as one command runs: try the
# Slurm examples on a laptop before the cluster (docs/scale-out.md, "Slurm on one machine").
# As root, with Debian's or Ubuntu's `slurmctld slurmd slurm-client munge` installed:
#
#   examples/scale-out/slurm-one-node.sh DIR [COMMAND [ARG…]]
#   sudo examples/scale-out/slurm-one-node.sh /tmp/slurm        # a shell in the cluster
#   sudo examples/scale-out/slurm-one-node.sh /tmp/slurm sbatch --wait --array=0-3 \
#     --cpus-per-task=1 examples/scale-out/slurm-sweep.sh
#
# It writes DIR/munge.key and DIR/slurm.conf (this host as controller and only node, its cores
# as CPUs, ProctrackType=proctrack/linuxproc and TaskPlugin=task/none so that no cgroups are
# needed, fresh state and spool folders in DIR), starts munged on a socket in DIR, then
# `slurmctld -i` and `slurmd`, waits until the node is idle, and runs COMMAND (default: an
# interactive $SHELL) with SLURM_CONF=DIR/slurm.conf exported, so that sbatch, squeue and
# sinfo talk to this cluster. When COMMAND ends, however it ends (or if a daemon does not come
# up), the cluster's jobs are cancelled and the three daemons it started are stopped by their
# PIDs, and waited for. The exit status is COMMAND's.
#
# Nothing outside DIR is read or written: no /etc/slurm, no system munged, and ports 16817 and
# 16818 (SLURMCTLD_PORT, SLURMD_PORT) rather than Slurm's own, so that a real installation on
# the machine is not disturbed. DIR/NAME.log are the daemons' logs, DIR/daemons their names and
# PIDs.
set -euo pipefail

if [ $# -lt 1 ]; then
  sed -n '5,8p' "$0" >&2
  exit 2
fi
mkdir -p "$1"
dir=$(cd "$1" && pwd)
shift
[ $# -gt 0 ] || set -- "${SHELL:-bash}" -i

missing=()
for cmd in munged slurmctld slurmd sbatch; do
  command -v "$cmd" >/dev/null 2>&1 || missing+=("$cmd")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "slurm-one-node: ${missing[*]} not found: expected Slurm and MUNGE installed" \
    "(Debian, Ubuntu: apt-get install slurmctld slurmd slurm-client munge)" >&2
  exit 1
fi
if [ "$(id -u)" != 0 ]; then
  echo "slurm-one-node: must run as root (slurmd starts each job as its user)" >&2
  exit 1
fi

conf=$dir/slurm.conf
export SLURM_CONF=$conf
host=$(hostname -s)
names=() pids=()

# alive PID: the process exists and is not a zombie.
alive() {
  local state
  state=$(sed -n 's/^State:[[:space:]]*\([A-Z]\).*/\1/p' "/proc/$1/status" 2>/dev/null) || return 1
  [ -n "$state" ] && [ "$state" != Z ]
}

# children PID: the live processes whose parent is PID, and theirs.
children() {
  local p
  for p in /proc/[0-9]*; do
    if [ "$(awk '{print $4}' "$p/stat" 2>/dev/null)" = "$1" ]; then
      echo "${p#/proc/}"
      children "${p#/proc/}"
    fi
  done
}

# gone PID…: wait up to 10 s for the PIDs to exit, then SIGKILL those left.
gone() {
  local pid i
  for ((i = 0; i < 100; i++)); do
    for pid in "$@"; do alive "$pid" && break; done
    alive "$pid" || return 0
    sleep 0.1
  done
  for pid in "$@"; do
    if alive "$pid"; then
      echo "slurm-one-node: PID $pid did not stop on SIGTERM: SIGKILL" >&2
      kill -KILL "$pid" 2>/dev/null || true
    fi
  done
}

# stragglers: the live job steps (slurmstepd) and job programs (SLURM_JOB_ID set) that carry
# this cluster's SLURM_CONF in their environment, should a daemon have died under them.
stragglers() {
  local p env
  for p in /proc/[0-9]*; do
    case ${p#/proc/} in "$$" | "$BASHPID") continue ;; esac
    env=$({ tr '\0' '\n' <"$p/environ"; } 2>/dev/null) || continue
    grep -qxF "SLURM_CONF=$conf" <<<"$env" || continue
    if [ "$(cat "$p/comm" 2>/dev/null)" = slurmstepd ] || grep -q '^SLURM_JOB_ID=' <<<"$env"; then
      alive "${p#/proc/}" && echo "${p#/proc/}"
    fi
  done
}

# The cluster's jobs, then the daemons in the reverse order of their start, each with any
# process it started (slurmctld's slurmscriptd), then any straggler.
stop() {
  local i jobs k pid below=() left=()
  trap '' INT TERM # a second signal must not cut the stop short
  if [ ${#pids[@]} -ge 2 ] && alive "${pids[1]}"; then
    jobs=$(squeue -h -o %i 2>/dev/null || true)
    if [ -n "$jobs" ]; then
      # shellcheck disable=SC2086 # one job ID per word
      scancel $jobs 2>/dev/null || true
      for ((i = 0; i < 300; i++)); do
        [ -z "$(squeue -h -o %i 2>/dev/null || true)" ] && break
        sleep 0.1
      done
    fi
  fi
  # Each job step's slurmstepd holds a socket HOST_JOB.STEP in the spool folder until it ends.
  for ((i = 0; i < 300; i++)); do
    [ ${#pids[@]} -ge 3 ] && alive "${pids[2]}" || break
    compgen -G "$dir/spool/${host}_[0-9]*.[0-9]*" >/dev/null || break
    sleep 0.1
  done
  for ((k = ${#pids[@]} - 1; k >= 0; k--)); do
    pid=${pids[k]}
    mapfile -t below < <(children "$pid")
    kill -TERM "$pid" 2>/dev/null || true
    gone "$pid"
    wait "$pid" 2>/dev/null || true
    if [ ${#below[@]} -gt 0 ]; then
      kill -TERM "${below[@]}" 2>/dev/null || true
      gone "${below[@]}"
    fi
  done
  [ ${#pids[@]} = 0 ] || echo "slurm-one-node: stopped ${names[*]} (PIDs ${pids[*]})" >&2
  pids=()
  mapfile -t left < <(stragglers)
  if [ ${#left[@]} -gt 0 ]; then
    echo "slurm-one-node: stopping what the cluster left running: PIDs ${left[*]}" >&2
    kill -TERM "${left[@]}" 2>/dev/null || true
    gone "${left[@]}"
  fi
}
trap stop EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# start NAME COMMAND…: COMMAND, a daemon in the foreground, in the background and in a session
# of its own (so that a Ctrl-C or a signal to our process group leaves it to `stop`, which
# ends the jobs first); output to DIR/NAME.log. setsid execs COMMAND: $! is the daemon.
start() {
  local name=$1
  shift
  setsid "$@" </dev/null >>"$dir/$name.log" 2>&1 &
  names+=("$name")
  pids+=("$!")
  echo "$name $!" >>"$dir/daemons"
}

# until_ready WHAT COMMAND…: retry COMMAND for up to 30 s; fail with the logs if it never works.
until_ready() {
  local what=$1 i
  shift
  for ((i = 0; i < 300; i++)); do
    "$@" >/dev/null 2>&1 && return 0
    alive "${pids[-1]}" || break
    sleep 0.1
  done
  echo "slurm-one-node: $what; the end of the logs:" >&2
  tail -n 15 "$dir"/*.log >&2 || true
  exit 1
}

node_idle() {
  [ "$(sinfo -h -n "$host" -o %T)" = idle ]
}

rm -rf "$dir/state" "$dir/spool" "$dir"/*.log "$dir/daemons"
mkdir -p "$dir/state" "$dir/spool"
chmod 755 "$dir"
[ -s "$dir/munge.key" ] || (umask 077 && head -c 1024 /dev/urandom >"$dir/munge.key")
cat >"$conf" <<EOF
# A one-node cluster made by examples/scale-out/slurm-one-node.sh: this host is the
# controller and the only compute node. Everything it reads and writes is in $dir.
ClusterName=illum-one-node
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=${SLURMCTLD_PORT:-16817}
SlurmdPort=${SLURMD_PORT:-16818}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
# Quick turns for small jobs: a task starts within a second of a free CPU, and with finished
# jobs forgotten after 4 s, sbatch --wait looks every 2 s instead of backing off to 32 s.
SchedulerParameters=batch_sched_delay=0
MinJobAge=4
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

start munged munged --foreground --key-file="$dir/munge.key" --socket="$dir/munge.socket" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge.seed"
until_ready "munged is not listening on $dir/munge.socket" test -S "$dir/munge.socket"
start slurmctld slurmctld -D -i -f "$conf"
until_ready "slurmctld does not answer" scontrol ping
start slurmd slurmd -D -N "$host" -f "$conf"
until_ready "node $host is not idle" node_idle
echo "slurm-one-node: $host is up (munged, slurmctld, slurmd: PIDs ${pids[*]});" \
  "SLURM_CONF=$conf" >&2

status=0
"$@" || status=$?
exit "$status"
