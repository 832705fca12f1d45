#!/usr/bin/env bash
# End-to-end test of the Slurm recipe (tools/slurm): brings up a single-node Slurm (munged,
# slurmctld, slurmd) in a temporary folder, runs a 3-task array of tools/slurm/hitf_ablation.sbatch,
# merges the shards with tools/slurm/merge.sbatch (submitted with --dependency=afterok), runs the
# same grid unsharded and checks that the merged summary and decisions equal the unsharded ones.
#
#   tests/slurm/run_slurm_test.sh HITF_BINARY
#
# Exit 0: passed; 1: failed; 77: skipped (not root, or Slurm or munge not installed:
# apt-get install slurm-wlm munge). Everything lives in the temporary folder: its own munge key,
# socket, pid and log files, and free ports of its own, so a system munge or Slurm is not touched.
# The daemons it started, and the jobs' processes, are stopped on exit, whatever the outcome.
set -uo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 HITF_BINARY" >&2
  exit 1
fi
export PATH="$PATH:/usr/sbin:/sbin"
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
HITF=$(readlink -f "$1" 2>/dev/null || true)
if [ -z "$HITF" ] || [ ! -f "$HITF" ] || [ ! -x "$HITF" ]; then
  echo "FAIL: $1 is not an executable file" >&2
  exit 1
fi

skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root (it starts munged, slurmctld and slurmd)"
for tool in munged munge slurmctld slurmd sbatch sinfo squeue scancel python3; do
  command -v "$tool" >/dev/null || skip "$tool not found (apt-get install slurm-wlm munge)"
done

now() { date +%s.%N; }
since() { python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$1" "$(now)"; }
T0=$(now)

# the temporary folder; the munge socket path must stay short (a unix socket path has <= 107 bytes)
D=$(mktemp -d "${TMPDIR:-/tmp}/hitf_slurm.XXXXXX") || { echo "FAIL: mktemp" >&2; exit 1; }
if [ ${#D} -gt 60 ]; then rmdir "$D"; D=$(mktemp -d /tmp/hitf_slurm.XXXXXX) || exit 1; fi
chmod 755 "$D"  # munged wants execute for all on the path to its socket
# every daemon and job process started from here carries this variable: the last resort of cleanup
export HITF_SLURM_TEST_DIR="$D"

# the pid of a daemon from its pid file, if it is still that program
pid_of() {  # FILE NAME
  local pid
  [ -f "$1" ] || return 1
  pid=$(tr -dc '0-9' <"$1")
  [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ] && echo "$pid"
}
stop_daemon() {  # PIDFILE NAME
  local pid i
  pid=$(pid_of "$1" "$2") || return 0
  kill -TERM "$pid" 2>/dev/null
  for ((i = 0; i < 100; i++)); do [ -d "/proc/$pid" ] || return 0; sleep 0.1; done
  echo "cleanup: $2 ($pid) did not stop on SIGTERM; SIGKILL" >&2
  kill -KILL "$pid" 2>/dev/null
  for ((i = 0; i < 50; i++)); do [ -d "/proc/$pid" ] || return 0; sleep 0.1; done
}
# processes other than this script that carry HITF_SLURM_TEST_DIR=$D (slurmstepd, the jobs' shells
# and hitf): stopped by their pids
stop_strays() {
  python3 - "$D" "$$" <<'PY'
import os, signal, sys, time
mark = b"HITF_SLURM_TEST_DIR=" + sys.argv[1].encode()
skip = {os.getpid(), os.getppid(), int(sys.argv[2])}
def strays():
    found = []
    for p in os.listdir("/proc"):
        if not p.isdigit() or int(p) in skip:
            continue
        try:
            with open(f"/proc/{p}/environ", "rb") as f:
                if mark in f.read().split(b"\0"):
                    found.append(int(p))
        except OSError:
            pass
    return found
for sig in (signal.SIGTERM, signal.SIGKILL):
    pids = strays()
    if not pids:
        break
    print(f"cleanup: {signal.Signals(sig).name} to {pids}", file=sys.stderr)
    for p in pids:
        try:
            os.kill(p, sig)
        except OSError:
            pass
    for _ in range(50):
        if not strays():
            break
        time.sleep(0.1)
PY
}
cleanup() {
  local rc=$? i
  trap - EXIT INT TERM
  set +e
  if pid_of "$D/slurmctld.pid" slurmctld >/dev/null; then
    scancel --quiet --user=root >/dev/null 2>&1
    for ((i = 0; i < 100; i++)); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  stop_daemon "$D/slurmd.pid" slurmd
  stop_daemon "$D/slurmctld.pid" slurmctld
  stop_daemon "$D/munge/munged.pid" munged
  stop_strays
  if [ "$rc" -ne 0 ] && [ -d "$D/log" ]; then
    for f in "$D"/log/*; do
      [ -s "$f" ] && { echo "--- $(basename "$f") (last lines)"; tail -n 15 "$f"; }
    done
  fi
  rm -rf "$D"
  echo "slurm test: total $(since "$T0") s, exit $rc"
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "FAIL: interrupted" >&2; exit 1' INT TERM
fail() { echo "FAIL: $*" >&2; exit 1; }

mkdir -p "$D/state" "$D/spool" "$D/log" "$D/munge" "$D/out" "$D/users/dev" "$D/users/test"
chmod 755 "$D/munge"

# two free TCP ports for slurmctld and slurmd
read -r CTLD_PORT SLURMD_PORT < <(python3 - <<'PY'
import random, socket
ports = []
for p in random.sample(range(20000, 40000), 400):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind(("0.0.0.0", p))
        ports.append(p)
    except OSError:
        pass
    finally:
        s.close()
    if len(ports) == 2:
        break
print(*ports)
PY
)
[ -n "${SLURMD_PORT:-}" ] || fail "found no free ports"

# munge with a key, socket, pid, seed and log of its own
dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none || fail "cannot write the munge key"
chmod 400 "$D/munge/munge.key"
SOCK="$D/munge/munge.socket"
munged --socket="$SOCK" --key-file="$D/munge/munge.key" --pid-file="$D/munge/munged.pid" \
       --seed-file="$D/munge/munged.seed" --log-file="$D/log/munged.log" ||
  fail "munged did not start"
for ((i = 0; i < 50; i++)); do [ -S "$SOCK" ] && break; sleep 0.1; done
munge -n -S "$SOCK" | unmunge -S "$SOCK" >/dev/null || fail "munge does not answer on $SOCK"

# slurm.conf: one node, this machine, everything in the temporary folder. MinJobAge=16 (finished
# jobs are kept 16 s, not 300) makes sbatch --wait poll every 8 s instead of backing off to 32 s.
H=$(hostname -s)
CPUS=$(nproc)
MEM=$(( $(awk '/^MemTotal:/ {print int($2 / 1024)}' /proc/meminfo) / 2 ))
cat >"$D/slurm.conf" <<CONF
ClusterName=hitftest
SlurmctldHost=$H(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
MinJobAge=16
NodeName=$H NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=main Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$D/slurm.conf"
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
state=""
deadline=$((SECONDS + 30))
while [ "$SECONDS" -lt "$deadline" ]; do
  state=$(sinfo -h -N -o %t 2>/dev/null | head -n 1)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || fail "the node is not idle after 30 s (sinfo: '${state}')"
echo "slurm test: munged, slurmctld (port $CTLD_PORT) and slurmd (port $SLURMD_PORT) up in $(since "$T0") s; node $H, $CPUS CPUs"

# a small grid: 3 users (2 dev, 1 test), S1-S3, 1 trial each: 9 episode runs
cp "$ROOT/scenes/users/dev/alice.json" "$ROOT/scenes/users/dev/bob.json" "$D/users/dev/" &&
  cp "$ROOT/scenes/users/test/kai.json" "$D/users/test/" || fail "cannot copy the user profiles"
GRID=(--quick --configs S1,S2,S3 --no-identity-reference --executor kinematic --users "$D/users")

# The long steps run in the background and are waited for, so that a signal (^C, a kill) reaches
# the trap at once; their time limits keep the whole test well under ctest's 600 s.
export HITF OUT="$D/out/slurm"
T=$(now)
timeout 240 sbatch --parsable --wait --array=1-3 --cpus-per-task=1 --time=10 --chdir="$D" \
  --output="$D/log/task_%a.out" "$ROOT/tools/slurm/hitf_ablation.sbatch" "${GRID[@]}" >"$D/jobid" &
wait $!
rc=$?
jid=$(head -n 1 "$D/jobid")
jid=${jid%%;*}
[ "$rc" -eq 0 ] || fail "the array job ${jid:-?} failed (sbatch --wait: exit $rc)"
echo "slurm test: array job $jid (3 tasks) done in $(since "$T") s"

T=$(now)
MERGED="$D/out/merged" timeout 60 sbatch --parsable --wait --dependency="afterok:$jid" --time=5 --chdir="$D" \
  --output="$D/log/merge.out" "$ROOT/tools/slurm/merge.sbatch" 3 >/dev/null &
wait $! || fail "the merge job failed"
echo "slurm test: merge job done in $(since "$T") s"

T=$(now)
timeout 180 "$HITF" ablation "${GRID[@]}" --jobs 1 --out "$D/out/unsharded" >"$D/log/unsharded.log" 2>&1 &
wait $! || fail "the unsharded run failed"
echo "slurm test: unsharded run (--jobs 1) done in $(since "$T") s"

python3 "$ROOT/tools/compare_ablation" "$D/out/merged/summary.json" "$D/out/unsharded/summary.json" \
  >"$D/log/compare.log" 2>&1 || { cat "$D/log/compare.log"; fail "the merged summary differs from the unsharded one"; }
# decisions.csv: equal row by row, latency columns (*_ms) aside; and the same stores
python3 - "$D/out/merged" "$D/out/unsharded" <<'PY' || fail "the merged decisions or stores differ from the unsharded ones"
import csv, json, os, sys
def rows(folder):
    with open(os.path.join(folder, "decisions.csv"), newline="") as f:
        r = csv.DictReader(f)
        keep = [c for c in r.fieldnames if not c.endswith("_ms")]
        return keep, [tuple(row[c] for c in keep) for row in r]
(ka, a), (kb, b) = rows(sys.argv[1]), rows(sys.argv[2])
if ka != kb:
    sys.exit(f"decisions.csv: columns differ: {ka} vs {kb}")
if len(a) != len(b) or not a:
    sys.exit(f"decisions.csv: {len(a)} rows merged vs {len(b)} unsharded")
for i, (x, y) in enumerate(zip(a, b)):
    if x != y:
        diff = [(k, p, q) for k, p, q in zip(ka, x, y) if p != q]
        sys.exit(f"decisions.csv row {i + 2} differs: {diff}")
s = json.load(open(os.path.join(sys.argv[1], "summary.json")))
if s.get("complete") is not True or s.get("runs") != s.get("grid_runs"):
    sys.exit(f"merged summary: complete={s.get('complete')}, runs {s.get('runs')} of {s.get('grid_runs')}")
def files(folder):
    root = os.path.join(folder, "stores")
    return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs)
if files(sys.argv[1]) != files(sys.argv[2]):
    sys.exit(f"stores differ: {files(sys.argv[1])} vs {files(sys.argv[2])}")
print(f"slurm test: {len(a)} decisions equal (latency columns aside), {s['runs']} runs, stores {files(sys.argv[1])}")
PY
echo "slurm test: PASS (the merged summary equals the unsharded one)"
exit 0
