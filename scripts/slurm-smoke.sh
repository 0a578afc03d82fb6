#!/usr/bin/env bash
# The README's Slurm job array on a real single-node Slurm (slurm-wlm and munge from
# Debian's packages, on localhost, as root), checked against one process:
#
#   1. the README's fenced job script is byte-identical to scripts/sweep.sbatch;
#   2. slurm-wlm and munge are installed with apt-get when missing;
#   3. munged, slurmctld and slurmd start on localhost, sized from nproc and free;
#   4. scripts/sweep.sbatch runs as an array of 4 shards of a small sweep; one task is
#      cancelled after its first result line and before its last, then resubmitted alone
#      (sbatch --array=K), and its shard directory resumes;
#   5. `paddysim merge` of the shards gives the bytes (SHA-256 of results.jsonl,
#      summary.json, summary.csv) of a one-process `paddysim sweep`.
#
# The daemons it started are stopped by their process ids on every exit (trap). Any
# failure, a machine that cannot run the daemons included, exits non-zero with a message
# saying which step failed and the ends of the logs to read. It prints the seconds of
# each phase at the end.
#
# Environment: PADDYSIM (the binary; default ${CARGO_TARGET_DIR:-target}/debug/paddysim
# from the repository root, which `cargo test --workspace` builds), SMOKE_SWEEP (default
# scripts/slurm-smoke-sweep.json), SMOKE_README (default README.md), SMOKE_STATE (the
# Slurm configuration, state and logs, default /var/tmp/paddysim-slurm-smoke), SMOKE_TIMEOUT
# (seconds for each wait, default 120), SMOKE_KEEP=1 (keep the sweep outputs).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
job_script="$repo/scripts/sweep.sbatch"
sweep_file="$(realpath "${SMOKE_SWEEP:-scripts/slurm-smoke-sweep.json}")"
readme="${SMOKE_README:-README.md}"
state="${SMOKE_STATE:-/var/tmp/paddysim-slurm-smoke}"
timeout_s="${SMOKE_TIMEOUT:-120}"
shards=4
victim=1
ctld_port=16817 # not Slurm's 6817/6818, so that a real Slurm on the machine is left alone
slurmd_port=16818

log="$state/log"
run="$state/run"
work=""
step="start"
made_policy_rc=""
installed=""
munged_pid=""
ctld_pid=""
slurmd_pid=""
jobs_submitted=()
timings=()
t_phase=${EPOCHREALTIME/./}
t_start=$t_phase

say() { printf 'slurm-smoke: %s\n' "$*" >&2; }
die() {
  say "FAILED ($step): $*"
  exit 1
}

# Elapsed seconds of the phase that just ended.
mark() {
  local now=${EPOCHREALTIME/./} us
  us=$((now - t_phase))
  timings+=("$(printf '%-22s %4d.%01d s' "$1" $((us / 1000000)) $((us % 1000000 / 100000)))")
  t_phase=$now
}

print_timings() {
  local now=${EPOCHREALTIME/./} us
  us=$((now - t_start))
  say "timings:"
  local line
  for line in "${timings[@]}"; do printf '  %s\n' "$line" >&2; done
  printf '  %-22s %4d.%01d s\n' "total" $((us / 1000000)) $((us % 1000000 / 100000)) >&2
}

# A process id that is still the named program (a recycled id is left alone).
is_alive() {
  local pid=$1 name=$2
  [ -n "$pid" ] && [ -r "/proc/$pid/comm" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]
}

# Stop one process by its id: TERM, then KILL after 10 s.
stop_pid() {
  local pid=$1 name=$2
  is_alive "$pid" "$name" || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 100); do
    is_alive "$pid" "$name" || { say "stopped $name (pid $pid)"; return 0; }
    sleep 0.1
  done
  kill -KILL "$pid" 2>/dev/null || true
  say "killed $name (pid $pid) after 10 s"
}

show_logs() {
  # This run's logs only. A daemon's stderr repeats its log file, but for what it said
  # before opening it.
  local f files=()
  [ -n "$installed" ] && files+=("$log/apt.log")
  [ -n "$munged_pid" ] && files+=("$log/munged.log")
  for f in slurmctld slurmd; do
    [ "$f" = slurmctld ] && [ -z "$ctld_pid" ] && continue
    [ "$f" = slurmd ] && [ -z "$slurmd_pid" ] && continue
    if [ -s "$log/$f.log" ]; then files+=("$log/$f.log"); else files+=("$log/$f.stderr"); fi
  done
  [ -n "$work" ] && files+=("$work"/paddysim-sweep-*.log)
  for f in "${files[@]}"; do
    [ -s "$f" ] || continue
    printf '\n----- last lines of %s -----\n' "$f" >&2
    tail -n 15 "$f" >&2
  done
}

cleanup() {
  local rc=$?
  set +e
  trap - EXIT
  if [ ${#jobs_submitted[@]} -gt 0 ] && is_alive "$ctld_pid" slurmctld; then
    # Their tasks would outlive slurmd (slurmstepd runs on its own).
    local ids
    ids="$(IFS=,; echo "${jobs_submitted[*]}")"
    scancel "${jobs_submitted[@]}" 2>/dev/null
    for _ in $(seq 50); do
      [ -z "$(squeue -h -o %i -j "$ids" 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  stop_pid "$slurmd_pid" slurmd
  stop_pid "$ctld_pid" slurmctld
  stop_pid "$munged_pid" munged
  rm -f "$run"/slurmd.pid "$run"/slurmctld.pid "$run"/munged.pid
  [ -n "$made_policy_rc" ] && rm -f /usr/sbin/policy-rc.d
  if [ "$rc" -ne 0 ]; then
    show_logs
    if [ -n "$ctld_pid" ]; then
      say "FAILED at step '$step' (exit $rc). Logs: $log/slurmctld.log, $log/slurmd.log${work:+, $work/paddysim-sweep-*.log (task logs); outputs kept in $work}"
    else
      say "FAILED at step '$step' (exit $rc)"
    fi
  elif [ -n "$work" ] && [ "${SMOKE_KEEP:-}" != 1 ]; then
    rm -rf "$work"
  fi
  print_timings
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Wait until a job (all its array tasks) has left the queue.
wait_job() {
  local id=$1 t0=$SECONDS
  while [ -n "$(squeue -h -o %i -j "$id" 2>/dev/null)" ]; do
    [ $((SECONDS - t0)) -lt "$timeout_s" ] || die "job $id still queued after ${timeout_s} s (squeue: $(squeue -h -j "$id" 2>&1 | tr '\n' ';'))"
    is_alive "$ctld_pid" slurmctld || die "slurmctld died"
    is_alive "$slurmd_pid" slurmd || die "slurmd died"
    sleep 0.5
  done
}

# The state of array task K of a job, from slurmctld (kept MinJobAge seconds after the
# end); empty while the task is still pending inside the array's record (ArrayTaskId=1-3).
task_state() {
  local id=$1 k=$2
  { scontrol -o show job "$id" 2>/dev/null || true; } |
    awk -v k="$k" '$0 ~ ("(^| )ArrayTaskId=" k "( |$)") {
      for (i = 1; i <= NF; i++) if ($i ~ /^JobState=/) { sub(/^JobState=/, "", $i); print $i; exit }
    }'
}

# --- 1. the README shows the job script verbatim -------------------------------------
step="README include check"
[ -f "$readme" ] || die "no $readme"
marker_begin='<!-- include: scripts/sweep.sbatch -->'
marker_end='<!-- end include -->'
grep -qxF "$marker_begin" "$readme" || die "$readme has no line '$marker_begin'"
block="$(awk -v b="$marker_begin" -v e="$marker_end" '
  $0 == b { inside = 1; n = 0; next }
  inside && $0 == e { inside = 0; done = 1; exit }
  inside { line[++n] = $0 }
  END {
    if (!done || n < 2 || line[1] !~ /^```/ || line[n] != "```") exit 1
    for (i = 2; i < n; i++) print line[i]
  }' "$readme")" || die "$readme: the include block must be a fenced code block between '$marker_begin' and '$marker_end'"
if ! diff -u <(printf '%s\n' "$block") "$job_script" >&2; then
  die "the README's job script has drifted from scripts/sweep.sbatch (diff above: README first)"
fi
say "README's job script = scripts/sweep.sbatch"

step="paddysim binary"
bin="${PADDYSIM:-${CARGO_TARGET_DIR:-target}/debug/paddysim}"
[ -x "$bin" ] || die "no paddysim binary at $bin (run cargo build, or set PADDYSIM)"
bin="$(realpath "$bin")"
step="root check"
[ "$(id -u)" -eq 0 ] || die "must run as root (apt-get install, munged, slurmctld and slurmd)"

# --- 2. install ----------------------------------------------------------------------
step="install slurm-wlm and munge"
missing=()
for c in sbatch squeue scontrol scancel sinfo slurmctld slurmd munged munge unmunge; do
  command -v "$c" >/dev/null || missing+=("$c")
done
mkdir -p "$log" "$run"
if [ ${#missing[@]} -gt 0 ]; then
  say "installing slurm-wlm and munge (missing: ${missing[*]})"
  installed=1
  command -v apt-get >/dev/null || die "no apt-get to install slurm-wlm and munge"
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    # The packages must not start their services: this script starts its own daemons.
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
    chmod 755 /usr/sbin/policy-rc.d
    made_policy_rc=1
  fi
  {
    apt-get update &&
      DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge
  } >"$log/apt.log" 2>&1 || die "apt-get failed (see $log/apt.log)"
  if [ -n "$made_policy_rc" ]; then
    rm -f /usr/sbin/policy-rc.d
    made_policy_rc=""
  fi
  for c in "${missing[@]}"; do command -v "$c" >/dev/null || die "$c still missing after the install"; done
fi
mark "install"

# --- 3. daemons ----------------------------------------------------------------------
step="stop stale daemons"
# Daemons an earlier run left (killed before its trap ran), by the ids it recorded; first
# its jobs, which would go on running without slurmd (this cluster has only ours).
if [ -s "$run/slurmctld.pid" ] && is_alive "$(cat "$run/slurmctld.pid")" slurmctld &&
  [ -f "$state/etc/slurm.conf" ]; then
  say "an earlier run left slurmctld running: cancelling its jobs"
  SLURM_CONF="$state/etc/slurm.conf" scancel --user=root 2>/dev/null || true
  for _ in $(seq 50); do
    [ -z "$(SLURM_CONF="$state/etc/slurm.conf" squeue -h -o %i 2>/dev/null)" ] && break
    sleep 0.2
  done
fi
for name in slurmd slurmctld munged; do
  if [ -s "$run/$name.pid" ]; then
    pid="$(cat "$run/$name.pid")"
    if is_alive "$pid" "$name"; then
      say "an earlier run left $name running (pid $pid): stopping it"
      stop_pid "$pid" "$name"
    fi
    rm -f "$run/$name.pid"
  fi
done

step="start munged"
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  say "munged already runs here (not started by this script): using it"
else
  if [ ! -s /etc/munge/munge.key ]; then
    install -d -o munge -g munge -m 0700 /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
  install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
  install -d -o munge -g munge -m 0755 /run/munge
  setpriv --reuid=munge --regid=munge --init-groups -- munged --foreground --force \
    >"$log/munged.log" 2>&1 &
  munged_pid=$!
  echo "$munged_pid" >"$run/munged.pid"
  for _ in $(seq 100); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    is_alive "$munged_pid" munged || die "munged exited (see $log/munged.log)"
    sleep 0.1
  done
  munge -n | unmunge >/dev/null 2>&1 || die "munge -n | unmunge fails after 10 s"
fi

step="configure slurm"
host="$(uname -n)"
host="${host%%.*}"
cpus="$(nproc)"
# 90 % of what is available: slurmd drains a node that has less than RealMemory.
mem_mb="$(free -m | awk '/^Mem:/ { print int((NF >= 7 ? $7 : $4) * 0.9) }')"
[ "$mem_mb" -ge 256 ] || die "only ${mem_mb} MB of memory available"
rm -rf "$state/ctld" "$state/spool"
mkdir -p "$state/etc" "$state/ctld" "$state/spool"
: >"$log/slurmctld.log"
: >"$log/slurmd.log"
# The clients and the daemons read this file instead of /etc/slurm/slurm.conf, and
# cgroup.conf beside it.
export SLURM_CONF="$state/etc/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# Written by paddysim's scripts/slurm-smoke.sh: a single-node Slurm on localhost.
ClusterName=paddysim-smoke
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$run/slurmctld.pid
SlurmdPidFile=$run/slurmd.pid
SlurmctldLogFile=$log/slurmctld.log
SlurmdLogFile=$log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
KillWait=5
MailProg=/bin/true
MinJobAge=600
# Start a submitted job at once (the default waits up to 3 s to batch submissions).
SchedulerParameters=batch_sched_delay=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=smoke Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
cat >"$state/etc/cgroup.conf" <<EOF
# Slurm 22.05 has no cgroup/disabled; slurmd needs a plugin it can load. Nothing is constrained.
CgroupPlugin=cgroup/v1
ConstrainCores=no
ConstrainRAMSpace=no
EOF

step="start slurmctld"
say "$(slurmctld -V), $(munged --version 2>&1 | head -n 1)"
slurmctld -D -i >"$log/slurmctld.stderr" 2>&1 &
ctld_pid=$!
echo "$ctld_pid" >"$run/slurmctld.pid"
for _ in $(seq 100); do
  scontrol ping 2>/dev/null | grep -q 'is UP' && break
  is_alive "$ctld_pid" slurmctld || die "slurmctld exited (see $log/slurmctld.log and slurmctld.stderr)"
  sleep 0.2
done
scontrol ping 2>/dev/null | grep -q 'is UP' || die "slurmctld not answering after 20 s"

step="start slurmd"
slurmd -D -N "$host" >"$log/slurmd.stderr" 2>&1 &
slurmd_pid=$!
echo "$slurmd_pid" >"$run/slurmd.pid"
node_state=""
for _ in $(seq 150); do
  node_state="$(sinfo -h -N -n "$host" -o %t 2>/dev/null | head -n 1)"
  [ "$node_state" = idle ] && break
  is_alive "$slurmd_pid" slurmd || die "slurmd exited (see $log/slurmd.log and slurmd.stderr)"
  sleep 0.2
done
[ "$node_state" = idle ] ||
  die "node $host is '${node_state:-unknown}', not idle, after 30 s: $(scontrol show node "$host" 2>&1 | grep -o 'Reason=.*' || true)"
say "slurmctld (pid $ctld_pid) and slurmd (pid $slurmd_pid) up: node $host, $cpus CPUs, ${mem_mb} MB"
mark "daemons up"

# --- 4. the array --------------------------------------------------------------------
step="submit the array"
work="$(mktemp -d /tmp/paddysim-slurm-smoke.XXXXXX)"
mkdir -p "$work/bin"
ln -s "$bin" "$work/bin/paddysim"
export PATH="$work/bin:$PATH"
# What a user sets for their own sweep; sbatch passes the environment on (--export=ALL).
export SWEEP="$sweep_file" RUNS=runs SHARDS=$shards
submit() {
  sbatch --parsable --chdir="$work" --cpus-per-task=1 "$@" "$job_script"
}
array_id="$(submit --array=0-$((shards - 1)))" || die "sbatch refused the array"
array_id="${array_id%%;*}"
jobs_submitted+=("$array_id")
say "array job $array_id: tasks 0-$((shards - 1)) of $job_script"

step="cancel task $victim mid-run"
results="$work/runs/shard-$victim/results.shard-$victim-of-$shards.jsonl"
t0=$SECONDS
n=0
until [ -s "$results" ] && [ "$(wc -l <"$results")" -ge 1 ]; do
  [ $((SECONDS - t0)) -lt "$timeout_s" ] || die "task $victim wrote no result in ${timeout_s} s"
  if [ $((++n % 20)) -eq 0 ]; then
    s="$(task_state "$array_id" "$victim")"
    case "$s" in
      PENDING | CONFIGURING | RUNNING | "") ;;
      *) die "array task $victim ended $s before its first result (log: $work/paddysim-sweep-${array_id}_$victim.log)" ;;
    esac
  fi
  sleep 0.05
done
scancel "${array_id}_${victim}" || die "scancel ${array_id}_${victim} failed"
# The state says CANCELLED at once; the task has stopped when it has left the queue.
for _ in $(seq 150); do
  [ -z "$(squeue -h -o %t -j "${array_id}_${victim}" 2>/dev/null)" ] && break
  sleep 0.1
done
[ -z "$(squeue -h -o %t -j "${array_id}_${victim}" 2>/dev/null)" ] ||
  die "task $victim still in the queue 15 s after scancel"
killed_state="$(task_state "$array_id" "$victim")"
[ "$killed_state" = CANCELLED ] ||
  die "task $victim is ${killed_state:-gone} after scancel: it ended before it could be killed (the sweep is too small?)"
kept=$(wc -l <"$results")
say "task $victim cancelled with $kept result lines in its shard"

step="the array's other tasks"
wait_job "$array_id"
for k in $(seq 0 $((shards - 1))); do
  [ "$k" -eq "$victim" ] && continue
  s="$(task_state "$array_id" "$k")"
  [ "$s" = COMPLETED ] || die "array task $k ended $s (log: $work/paddysim-sweep-${array_id}_$k.log)"
done
mark "array done"

step="resubmit task $victim"
re_id="$(submit --array="$victim")" || die "sbatch refused the resubmission"
re_id="${re_id%%;*}"
jobs_submitted+=("$re_id")
wait_job "$re_id"
s="$(task_state "$re_id" "$victim")"
[ "$s" = COMPLETED ] || die "resubmitted task $victim ended $s (log: $work/paddysim-sweep-${re_id}_$victim.log)"
total=$(wc -l <"$results")
[ "$kept" -lt "$total" ] || die "task $victim had all $total results when cancelled: not killed mid-run"
grep -q ": $kept done, $((total - kept)) to run" "$work/paddysim-sweep-${re_id}_$victim.log" ||
  die "the resubmitted task did not resume from $kept done (log: $work/paddysim-sweep-${re_id}_$victim.log)"
say "task $victim resubmitted as job $re_id: resumed from $kept of $total"
mark "resubmit"

# --- 5. one process, merge, compare --------------------------------------------------
step="one-process sweep"
paddysim sweep "$sweep_file" --out "$work/single" --threads "$cpus" --no-figures \
  >"$work/single.log" 2>&1 || die "paddysim sweep failed (see $work/single.log)"
mark "one-process run"

step="merge and compare"
paddysim merge "$work"/runs/shard-* --out "$work/runs/merged" --no-figures \
  >"$work/merge.log" 2>&1 || die "paddysim merge failed (see $work/merge.log)"
! grep -q 'warning' "$work/merge.log" || die "merge: $(grep warning "$work/merge.log")"
for f in results.jsonl summary.json summary.csv; do
  a="$(sha256sum <"$work/single/$f" | cut -d' ' -f1)"
  b="$(sha256sum <"$work/runs/merged/$f" | cut -d' ' -f1)"
  [ "$a" = "$b" ] || die "$f differs: one process $a, merged shards $b"
  say "$f identical: sha256 $a"
done
mark "merge and compare"

step="stop the daemons"
say "PASSED: $shards-task array of $(wc -l <"$work/single/results.jsonl") runs, task $victim cancelled and resubmitted, merge = one process"
