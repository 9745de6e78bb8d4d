#!/usr/bin/env bash
# A real one-node Slurm cluster on localhost for tests/slurm/test_slurm.py, then the test itself.
#
#   tests/slurm/run.sh            # as root: installs, starts, tests, stops (about 4 minutes)
#   tests/slurm/run.sh bash       # the same cluster for a command of your own instead of the test
#
# Installs slurmctld, slurmd, the Slurm clients and munge from Debian's packages when missing, and
# checks that `make setup` put the Snakemake Slurm executor plugin into .venv. The daemons are
# started directly, without systemd, with a freshly generated munge key, from a private state
# folder (IMAGEMECH_SLURM_DIR, default /tmp/imagemech-slurm: munge's socket path must stay short)
# and on ports of their own. Every wait is bounded, and the EXIT trap stops all the daemons this
# script started (and their jobs), whether the test passed or not.
#
# Everything runs in a private mount namespace in which the state folder's etc/ is mounted on
# /etc/slurm. Slurm's clients must find slurm.conf at that default path: the plugin's job step
# strips SLURM_* variables, SLURM_CONF included, before its inner srun. The host's /etc/slurm is
# never written, so a system Slurm on the same machine is left alone.
set -euo pipefail
self=$(readlink -f "$0")
cd "$(dirname "$self")/../.."
repo=$PWD
state=${IMAGEMECH_SLURM_DIR:-/tmp/imagemech-slurm}
ctld_port=${IMAGEMECH_SLURM_PORT:-16817}   # slurmd listens on the next port

log() { echo "slurm-test: $*"; }
die() { log "$*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || die "needs root (it installs packages, mounts, and runs slurmd)"
[ -x "$repo/.venv/bin/snakemake" ] || die ".venv is missing: run 'make setup' first"
[ -x "$repo/build/bin/culsm" ] || die "build/bin/culsm is missing: run 'make engine' first"

if [ -z "${IMAGEMECH_SLURM_NAMESPACE:-}" ]; then
  start=$(date +%s)
  # --- install (on the host: packages and .venv are meant to stay) -------------------------------
  missing=()
  for cmd in slurmctld slurmd sbatch srun squeue sinfo scancel munged mungekey unshare; do
    command -v "$cmd" >/dev/null || missing+=("$cmd")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing Slurm and munge (missing: ${missing[*]})"
    # --no-install-recommends: the recommended extras (slurmdbd, mail, X11 tools) are not needed.
    timeout 300 apt-get update -qq
    DEBIAN_FRONTEND=noninteractive timeout 300 apt-get install -y -qq --no-install-recommends \
      slurmctld slurmd slurm-client munge util-linux >/dev/null
  fi
  # The executor plugin is a project dependency: `make setup` (run by `make test`) installs it.
  "$repo/.venv/bin/python" -c "import snakemake_executor_plugin_slurm" \
    || { echo "snakemake-executor-plugin-slurm is missing from .venv: run make setup" >&2; exit 1; }
  log "installed in $(( $(date +%s) - start )) s"
  exec unshare --mount --propagation private \
    env IMAGEMECH_SLURM_NAMESPACE=1 IMAGEMECH_SLURM_START="$start" bash "$self" "$@"
fi
start=$IMAGEMECH_SLURM_START

# --- a clean state folder (stopping daemons a previous, killed run may have left) ----------------
conf=$state/etc/slurm.conf
stop_pid() {  # stop_pid NAME PIDFILE: TERM, wait up to 15 s, then KILL
  local name=$1 file=$2 pid
  [ -s "$file" ] || return 0
  pid=$(cat "$file")
  # Only a pid this harness recorded, and only while it still runs that daemon (pid reuse).
  if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 30); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
    if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid"; fi
  fi
  rm -f "$file"
}
stop_all() {
  if [ -s "$state/run/slurmctld.pid" ] && [ -f "$conf" ]; then
    # Jobs first: their slurmstepd outlive slurmd, and scancel needs the daemons and munge.
    SLURM_CONF=$conf timeout 20 scancel --quiet --user=root 2>/dev/null || true
    for _ in $(seq 20); do
      [ -z "$(SLURM_CONF=$conf timeout 5 squeue -h -o %i 2>/dev/null)" ] && break
      sleep 1
    done
  fi
  stop_pid slurmd "$state/run/slurmd.pid"
  stop_pid slurmctld "$state/run/slurmctld.pid"
  stop_pid munged "$state/run/munged.pid"
}
stop_all
rm -rf "$state"
# Readable by all where clients look (slurm.conf, munge's socket); the key and spools root's only.
mkdir -p "$state" && chmod 0755 "$state"
mkdir -m 0755 "$state"/{etc,munge,work}
mkdir -m 0700 "$state"/{key,run,log,ctld,slurmd}

cleanup() {
  local rc=$?
  trap - EXIT
  stop_all
  if [ -f "$state/work/durations.txt" ]; then
    log "snakemake runs (working directories under $state/work):"
    cat "$state/work/durations.txt"
  fi
  if [ "$rc" -ne 0 ]; then
    # The daemons' logs (their stdout, *.out, holds only what came before a log file could open).
    for f in "$state"/log/*.log; do [ -f "$f" ] && { echo "--- tail of $f"; tail -n 30 "$f"; }; done
  fi
  log "daemons stopped; exit code $rc; $(( $(date +%s) - start )) s in all"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM   # through the EXIT trap

# --- munge -------------------------------------------------------------------------------------
mungekey --create --bits=1024 --keyfile="$state/key/munge.key"
chmod 0400 "$state/key/munge.key"
# In the foreground munged logs to stderr, not to its --log-file.
munged --foreground --key-file="$state/key/munge.key" --socket="$state/munge/munge.socket" \
  --pid-file="$state/key/munged.pid" --seed-file="$state/key/munged.seed" > "$state/log/munged.log" 2>&1 &
echo $! > "$state/run/munged.pid"
for _ in $(seq 50); do [ -S "$state/munge/munge.socket" ] && break; sleep 0.2; done
[ -S "$state/munge/munge.socket" ] || die "munged did not create its socket within 10 s"

# --- slurm.conf: one node, localhost, this machine's cores and memory ----------------------------
# slurmd -C reads the hardware (sockets, cores, threads, memory); the node is declared exactly so,
# or slurmd would drain it. Memory is consumable (CR_Core_Memory) so the jobs' --mem is checked.
hw=$(slurmd -C)
node_hw=""
for key in CPUs Boards SocketsPerBoard CoresPerSocket ThreadsPerCore RealMemory; do
  value=$(sed -n "s/.* $key=\([0-9]*\).*/\1/p" <<< "$hw")
  [ -n "$value" ] || die "slurmd -C did not report $key: $hw"
  node_hw+="$key=$value "
done
cat > "$conf" <<EOF
# Written by tests/slurm/run.sh: a one-node test cluster on localhost.
ClusterName=imagemech-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$((ctld_port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$state/munge/munge.socket
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/slurmd
SlurmctldPidFile=$state/slurmctld.pidfile
SlurmdPidFile=$state/slurmd.pidfile
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
# No cgroups here (containers, CI): processes are tracked through /proc, tasks are not bound.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
# No slurmdbd: the Snakemake plugin reads job states from squeue (--slurm-status-command squeue),
# which lists finished jobs for MinJobAge seconds, longer than any test run.
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=3600
ReturnToService=2
SlurmdTimeout=60
KillWait=5
MailProg=/bin/true
NodeName=localhost NodeAddr=127.0.0.1 $node_hw State=UNKNOWN
# The profile's partitions (profiles/slurm/config.yaml): cpu for most jobs, gpu for CuLSM. This
# node has no GPU and declares no GRES, so a job that asks for one is refused at submission.
PartitionName=cpu Nodes=localhost Default=YES MaxTime=INFINITE State=UP
PartitionName=gpu Nodes=localhost MaxTime=INFINITE State=UP
EOF
mkdir -p /etc/slurm   # the mount point; Debian's packages already have it
mount --bind "$state/etc" /etc/slurm

slurmctld -D -i > "$state/log/slurmctld.out" 2>&1 &
echo $! > "$state/run/slurmctld.pid"
slurmd -D -N localhost > "$state/log/slurmd.out" 2>&1 &
echo $! > "$state/run/slurmd.pid"

node_state=""
for _ in $(seq 60); do
  node_state=$(timeout 5 sinfo -h -n localhost -o %T 2>/dev/null | head -n 1 || true)
  [ "$node_state" = idle ] && break
  for d in slurmctld slurmd munged; do
    kill -0 "$(cat "$state/run/$d.pid")" 2>/dev/null || die "$d exited during start-up"
  done
  sleep 1
done
[ "$node_state" = idle ] || die "node localhost is '${node_state:-unknown}', not idle, after 60 s"
log "cluster up at $(( $(date +%s) - start )) s: $(sinfo -h -o '%P %D nodes, %c cpus, %m MB, %T' | paste -sd ';')"

# --- the test ----------------------------------------------------------------------------------
# IMAGEMECH_SLURM_REQUIRED turns the test's skip-without-Slurm into a failure: here it must run.
export IMAGEMECH_SLURM_REQUIRED=1 IMAGEMECH_SLURM_WORK=$state/work CULSM_BIN=$repo/build/bin/culsm
if [ $# -gt 0 ]; then
  "$@"
else
  timeout 900 "$repo/.venv/bin/pytest" -q -p no:cacheprovider tests/slurm
fi
