#!/usr/bin/env bash
# A real one-node Slurm cluster in a temporary folder (docs/matrix.md, "On Slurm"): a generated
# slurm.conf (this host as the only node, with its real CPUs and memory, one partition, free
# ports, state, spool and logs in the folder, no cgroups), munged with its own key, socket and
# pid file, slurmctld and slurmd. Submits a 4-cell matrix (tiny synthetic scene, fast preset,
# 2 seeds x 2 variants) with `unislam matrix slurm --submit`, waits for the array (squeue, with a
# timeout), checks that every cell is done and the merged report's table, prints the sacct
# lines of the array (from the job completion log: no slurmdbd here) and stops every daemon at
# the end, on failure too. Where the daemons cannot start (not root, a package missing, a port
# taken), it says why, loudly, and exits 77, which ctest reports as skipped (SKIP_RETURN_CODE).
#
# Usage: slurm_matrix.sh UNISLAM_BIN   (ctest runs it with the built tool; label slurm)
set -uo pipefail
BIN=${1:?usage: slurm_matrix.sh UNISLAM_BIN}
TIMEOUT_S=${SLURM_TEST_TIMEOUT_S:-420}

skip() {
  echo "########################################################################" >&2
  echo "SKIPPED: the Slurm test cannot run here: $*" >&2
  echo "########################################################################" >&2
  exit 77
}
fail() {
  echo "FAILED: $*" >&2
  exit 1
}

[ "$(id -u)" -eq 0 ] || skip "not root (slurmd must run as root to start jobs as their user)"
for p in munged mungekey slurmctld slurmd sbatch squeue sacct scontrol python3; do
  command -v "$p" > /dev/null || skip "$p is missing (ci/install-deps.sh --slurm installs slurm-wlm and munge)"
done

T=$(mktemp -d /tmp/unislam-slurm.XXXXXX)
chmod 700 "$T"
pids=()
cleanup() {
  local rc=$?
  # Jobs first (so slurmd does not leave task processes behind), then the daemons by their pids.
  if [ -n "${SLURM_CONF:-}" ]; then scancel --quiet --user=root > /dev/null 2>&1 || true; fi
  for pidfile in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munged.pid"; do
    [ -f "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    kill "$pid" 2> /dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null || true
  done
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
    for log in slurmctld.log slurmd.log munged.log; do
      [ -f "$T/$log" ] && { echo "--- $log (last 30 lines)"; tail -n 30 "$T/$log"; } >&2
    done
  fi
  if [ "$rc" -eq 0 ] || [ "$rc" -eq 77 ]; then rm -rf "$T"; else echo "kept $T for inspection" >&2; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# Two free TCP ports, chosen by the kernel (bound and released; nothing else on the machine
# races for them in between in practice).
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')

# munged with its own key, socket, pid, log and seed files.
mungekey --create --keyfile="$T/munge.key" > /dev/null 2>&1 ||
  dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 600 "$T/munge.key"
munged --force --socket="$T/munge.socket" --key-file="$T/munge.key" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munged.seed" > "$T/munged.out" 2>&1 ||
  skip "munged does not start: $(cat "$T/munged.out")"
for _ in $(seq 50); do [ -S "$T/munge.socket" ] && break; sleep 0.1; done
[ -S "$T/munge.socket" ] || skip "munged started but made no socket $T/munge.socket"

# The node as slurmd sees it: real CPUs, sockets, cores, threads and memory.
node_line=$(slurmd -C 2> /dev/null | head -n 1)
[[ "$node_line" == NodeName=* ]] || skip "slurmd -C does not describe this host: $node_line"
node=$(sed 's/^NodeName=\([^ ]*\).*/\1/' <<< "$node_line")
hw=${node_line#NodeName=$node }
cpus=$(sed 's/.*CPUs=\([0-9]*\).*/\1/' <<< "$node_line")

cat > "$T/slurm.conf" <<EOF
ClusterName=unislamtest
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge.socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$T/jobcomp.txt
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
mkdir -p "$T/state" "$T/spool"
export SLURM_CONF="$T/slurm.conf"

slurmctld -f "$SLURM_CONF" > "$T/slurmctld.out" 2>&1 || skip "slurmctld does not start: $(cat "$T/slurmctld.out")"
slurmd -f "$SLURM_CONF" > "$T/slurmd.out" 2>&1 || skip "slurmd does not start: $(cat "$T/slurmd.out")"
up=""
for _ in $(seq 100); do
  state=$(sinfo -h -N -o '%T' 2> /dev/null | head -n 1)
  if [ "$state" = "idle" ]; then up=1; break; fi
  sleep 0.2
done
[ -n "$up" ] || skip "the node did not come up (sinfo state '${state:-none}'; logs: $(tail -n 5 "$T/slurmctld.log" "$T/slurmd.log" 2>&1))"
echo "slurm: node $node ($cpus CPUs) idle; slurmctld :$ctld_port, slurmd :$slurmd_port, SLURM_CONF=$SLURM_CONF"

# The matrix: 2 seeds x 2 variants on a tiny synthetic scene.
cat > "$T/spec.yaml" <<'EOF'
datasets:
  - {synth: {scene: room, size: 64x48, frames: 6}}
presets: [fast]
seeds: [0, 1]
variants:
  base: {}
  rw-none: {tracking.reweight.sdf: false, tracking.reweight.depth: false, tracking.reweight.rgb: false}
set: {mesh.voxel_m: 0.08}
evaluations: [traj, {mesh: {protocol: co-slam}}]
EOF
M="$T/matrix"
"$BIN" --log-level warning matrix plan "$T/spec.yaml" --out "$M" || fail "matrix plan"
out=$("$BIN" matrix slurm "$M" --partition test --cpus 1 --max-parallel 2 --time 10:00 --submit) ||
  fail "matrix slurm --submit: $out"
echo "$out"
job=$(sed -n 's/^submitted job \([0-9]*\)$/\1/p' <<< "$out")
[ -n "$job" ] || fail "no job id in: $out"
grep -q -- '--array=0-3%2' "$M/slurm/matrix.sbatch" || fail "the script has no --array=0-3%2"

deadline=$((SECONDS + TIMEOUT_S))
while squeue -h -j "$job" 2> /dev/null | grep -q .; do
  [ $SECONDS -lt $deadline ] || { squeue -j "$job"; fail "the array $job did not finish in ${TIMEOUT_S}s"; }
  sleep 2
done

# No slurmdbd here: accounting storage is off and sacct -c reads the job completion log
# (jobcomp/filetxt), which names an array task by its raw job id (the cells record theirs).
status=$("$BIN" matrix status "$M") || fail "matrix status"
echo "matrix status (with the sacct lines of the array):"
echo "$status"
grep -q "4 cells: 4 done, 0 running, 0 failed" <<< "$status" || fail "not all 4 cells done"
completed=$(grep -c " COMPLETED " <<< "$status")
[ "$completed" -eq 4 ] || fail "sacct shows $completed COMPLETED tasks, expected 4"
for i in 0 1 2 3; do
  grep -q "\"slurm\": \"${job}_$i (job " "$M/cells/$i/done" || fail "cell $i's done marker names no task ${job}_$i"
done
for i in 0 1 2 3; do
  ls "$M/cells/$i"/slurm-"${job}"_"$i".log > /dev/null || fail "no per-task log of cell $i"
done

"$BIN" matrix report "$M" || fail "matrix report"
table=$(awk '/Tracking: ATE/ {f = 1} f {print; if (/^$/ && ++n == 2) exit}' "$M/report/tables.md")
echo "merged table:"
echo "$table"
for v in base rw-none; do
  grep -Eq "^\| $v \| .*n=2" <<< "$table" || fail "the ATE table has no row '$v' over 2 seeds: $table"
done
echo "slurm matrix test: passed"
