#!/usr/bin/env bash
# End-to-end test of tools/slurm on a real Slurm: installs Debian's slurm-wlm and munge, starts
# a one-node cluster (munged, slurmctld, slurmd on 127.0.0.1, 2 CPUs) whose config, key, pid
# files, spool and logs all live in one temporary folder, submits a small batch as an 8-shard
# array with submit.sh, and checks that the merged results equal a local `epas-tuner batch` run
# over the same input byte for byte (both put in input order). Then checks that the merge
# refuses a shard output that lost a result and that submit.sh rejects bad options.
#
#   tools/slurm/selftest.sh [BIN]     # or EPAS_TUNER_BIN=BIN; default: cargo builds it
#
# Run as root on Debian (apt-get, and the daemons run as root). Uses only the loopback. The
# daemons are stopped by their pid files on exit, failure or not; the folder is removed on
# success (unless SLURM_SELFTEST_KEEP is set) and kept, its path printed, on failure for its logs.
set -euo pipefail
cd "$(dirname "$0")/../.."
started=$(date +%s)
say() { echo "selftest: $*"; }
fail() { echo "selftest: FAILED: $*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "run as root (it installs packages and runs the Slurm daemons)"

# Debian's packages; apt only when something is missing, so a second run needs no network.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
  ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
  command -v apt-get >/dev/null || fail "slurm-wlm and munge are missing and there is no apt-get"
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  # The packages' own services do not start in a container (policy-rc.d) and are not used.
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
slurm_version=$(slurmctld -V)

bin=${1:-${EPAS_TUNER_BIN:-}}
if [ -z "$bin" ]; then
  say "building epas-tuner (release, no GUI)"
  cargo build --release --no-default-features --bin epas-tuner --quiet
  bin=${CARGO_TARGET_DIR:-target}/release/epas-tuner
fi
[ -x "$bin" ] || fail "$bin: not an executable epas-tuner"
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

tmp=$(mktemp -d /tmp/slurm-selftest.XXXXXX)
# munged wants every folder above its socket searchable by all (mktemp makes it 0700).
chmod 755 "$tmp"
mkdir -p "$tmp/munge" "$tmp/run" "$tmp/log" "$tmp/spool/ctld" "$tmp/spool/d" "$tmp/job"
export SLURM_CONF=$tmp/slurm.conf

# Stops what this run started, by its pid files, in the reverse order; on every exit.
stop_pidfile() {
  local file=$1 pid n
  [ -s "$file" ] || return 0
  pid=$(cat "$file")
  kill "$pid" 2>/dev/null || return 0
  for n in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.2
  done
  kill -9 "$pid" 2>/dev/null || true
  echo "selftest: $file: pid $pid needed SIGKILL after 10 s" >&2
}
cleanup() {
  local status=$? pid
  set +e
  if [ -s "$tmp/run/slurmctld.pid" ]; then
    scancel --quiet --user=root 2>/dev/null
    for _ in $(seq 25); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.4
    done
  fi
  stop_pidfile "$tmp/run/slurmd.pid"
  stop_pidfile "$tmp/run/slurmctld.pid"
  stop_pidfile "$tmp/munge/munged.pid"
  # A job step (slurmstepd) outliving slurmd carries this run's SLURM_CONF in its environment.
  for pid in $(pgrep -x slurmstepd); do
    if tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qxF "SLURM_CONF=$SLURM_CONF"; then
      kill -9 "$pid" 2>/dev/null
    fi
  done
  if [ "$status" -eq 0 ] && [ -z "${SLURM_SELFTEST_KEEP:-}" ]; then
    rm -rf "$tmp"
  elif [ "$status" -eq 0 ]; then
    echo "selftest: kept $tmp (SLURM_SELFTEST_KEEP)"
  else
    for log in "$tmp"/log/*.log; do
      [ -f "$log" ] && { echo "--- last lines of $log" >&2; tail -n 15 "$log" >&2; }
    done
    echo "selftest: kept $tmp for its logs" >&2
  fi
  exit "$status"
}
trap cleanup EXIT

# Two free TCP ports on the loopback for slurmctld and slurmd (a cluster on this machine may
# hold Slurm's 6817/6818).
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')

say "munged with a key made for this run"
mungekey --create --keyfile="$tmp/munge/munge.key"
chmod 600 "$tmp/munge/munge.key"
munged --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munged.seed"

host=$(hostname -s)
# No cgroups in a container: processes are tracked through /proc and tasks are not bound.
# config_overrides: the node is the 2 CPUs written here, whatever the hardware reports.
# jobcomp/filetxt keeps each finished job's state; a short MinJobAge makes sbatch --wait poll
# every 8 s rather than every 32 s (it polls at most every MinJobAge / 2).
cat >"$SLURM_CONF" <<EOF
ClusterName=selftest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$tmp/spool/ctld
SlurmdSpoolDir=$tmp/spool/d
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$tmp/log/jobcomp.txt
MinJobAge=10
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmdParameters=config_overrides
NodeName=selftest NodeAddr=127.0.0.1 NodeHostname=$host CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=selftest Default=YES MaxTime=INFINITE State=UP
EOF

say "slurmctld (port $ctld_port) and slurmd (port $slurmd_port) on 127.0.0.1"
slurmctld -c -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF" -N selftest
for n in $(seq 60); do
  state=$(sinfo -h -N -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  [ "$n" -lt 60 ] || fail "the node is not idle after 30 s (sinfo: '${state}')"
  sleep 0.5
done

# The input: patches of the default car's ECU gains, one whole preset (presets/sedan.json), a
# line with a wrong path (an error record), a line batch cannot read and a blank line.
job=$tmp/job
python3 - "$job/input.jsonl" <<'PY'
import json, sys
lines = [{"id": "base", "set": {}}]
for path, gains in [("ecu.active_damping.gain", [0.5, 1.5, 2.0, 3.0]),
                    ("ecu.active_return.gain", [0.5, 1.5, 2.0]),
                    ("ecu.friction_compensation.gain", [0.5, 1.5]),
                    ("ecu.inertia_compensation.gain", [0.5])]:
    for g in gains:
        lines.append({"id": f"{path.split('.')[1]}-x{g}", "set": {path: g}})
lines.append({"id": "damping2-return0.5",
              "set": {"ecu.active_damping.gain": 2.0, "ecu.active_return.gain": 0.5}})
preset = json.load(open("presets/sedan.json"))
preset["ecu"]["active_damping"]["gain"] = 1.25
lines.append({"id": "whole-preset-damping1.25", "preset": preset})
lines.append({"id": "wrong-path", "set": {"ecu.no_such_block.gain": 1.0}})
with open(sys.argv[1], "w") as f:
    for k, line in enumerate(lines):
        f.write(json.dumps(line) + "\n")
        if k == 6:
            f.write("this line is not JSON\n\n")
PY
setups=$(grep -cv '^[[:space:]]*$' "$job/input.jsonl")

say "local run: epas-tuner batch over the $setups setups on 2 threads"
t0=$(date +%s)
status=0
"$bin" batch --in "$job/input.jsonl" --out "$job/local.jsonl" --threads 2 --quiet \
  2>"$job/local.err" || status=$?
local_s=$(($(date +%s) - t0))
# Exit 2: the unreadable line is reported (with its line number) after every other result.
[ "$status" -eq 2 ] || { cat "$job/local.err" >&2; fail "local batch exited $status, expected 2"; }
grep -q 'input.jsonl:8:' "$job/local.err" || fail "local batch did not report line 8"

say "cluster run: submit.sh --shards 8 --cpus-per-task 1 --wait"
t0=$(date +%s)
status=0
tools/slurm/submit.sh --in "$job/input.jsonl" --out "$job/merged.jsonl" --bin "$bin" \
  --shards 8 --cpus-per-task 1 --wait >"$job/submit.log" 2>&1 || status=$?
cluster_s=$(($(date +%s) - t0))
sed 's/^/  | /' "$job/submit.log"
[ "$status" -eq 2 ] || fail "submit.sh --wait exited $status, expected 2 (the unreadable line)"
grep -q 'input.jsonl:8: not valid JSON' "$job/submit.log" ||
  fail "the merge did not name input line 8 as unreadable"

array_id=$(sed -n 's/^submit: job array \([0-9]*\),.*/\1/p' "$job/submit.log")
[ -n "$array_id" ] || fail "no job array id in submit.sh's output"
# Slurm's record of the 8 tasks (the job completion log outlives MinJobAge): the shard holding
# the unreadable line fails with batch's exit 2.
tasks=$(awk -v id="$array_id" '{
    delete f
    for (i = 1; i <= NF; i++) { split($i, kv, "="); f[kv[1]] = substr($i, length(kv[1]) + 2) }
    if (f["ArrayJobId"] == id)
      print f["ArrayTaskId"], f["JobState"], f["ExitCode"], substr(f["StartTime"], 12) "-" substr(f["EndTime"], 12)
  }' "$tmp/log/jobcomp.txt" | sort -n)
while read -r task; do echo "  task $task"; done <<<"$tasks"
[ "$(echo "$tasks" | wc -l)" -eq 8 ] || fail "expected 8 array tasks, Slurm lists: $tasks"
if [ "$(grep -c ' COMPLETED 0:0 ' <<<"$tasks")" -ne 7 ] ||
  [ "$(grep -c ' FAILED 2:0 ' <<<"$tasks")" -ne 1 ]; then
  fail "expected 7 tasks COMPLETED and 1 FAILED with exit 2"
fi

# Local output in input order (batch writes in completion order), then byte for byte.
python3 - "$job/input.jsonl" "$job/local.jsonl" "$job/local.ordered.jsonl" <<'PY'
import json, sys
by_id = {}
for raw in open(sys.argv[2], "rb").read().split(b"\n")[:-1]:
    by_id[json.loads(raw)["id"]] = raw
with open(sys.argv[3], "wb") as out:
    for text in open(sys.argv[1], encoding="utf-8"):
        try:
            i = json.loads(text)["id"]
        except ValueError:
            continue
        if i in by_id:
            out.write(by_id.pop(i) + b"\n")
assert not by_id, f"local results for ids not in the input: {list(by_id)}"
PY
results=$(wc -l <"$job/merged.jsonl")
cmp "$job/local.ordered.jsonl" "$job/merged.jsonl" ||
  fail "the merged results differ from the local run's"
[ "$results" -eq $((setups - 1)) ] || fail "$results results for $setups setups, expected $((setups - 1))"
errors=$(grep -c '"error":"' "$job/merged.jsonl" || true)
[ "$errors" -eq 1 ] || fail "expected 1 error record (wrong-path), found $errors"

say "resume: shard 5 lost its output; the same submit.sh command reruns task 5 alone"
cp "$job/merged.jsonl" "$job/merged.first.jsonl"
rm "$job/merged.jsonl.shards/shard-0005.out.jsonl"
status=0
tools/slurm/submit.sh --in "$job/input.jsonl" --out "$job/merged.jsonl" --bin "$bin" \
  --shards 8 --cpus-per-task 1 --wait >"$job/resume.log" 2>&1 || status=$?
sed 's/^/  | /' "$job/resume.log"
[ "$status" -eq 2 ] || fail "the resumed submit.sh --wait exited $status, expected 2"
grep -q '^submit: job array [0-9]*, 1 task ' "$job/resume.log" || fail "the resume did not submit 1 task"
cmp "$job/merged.first.jsonl" "$job/merged.jsonl" || fail "the resumed merge differs from the first"

say "a task that dies without results fails the merge job, which names it"
printf '#!/bin/sh\necho "crashed before any result" >&2\nexit 101\n' >"$job/crash"
chmod +x "$job/crash"
status=0
tools/slurm/submit.sh --in "$job/input.jsonl" --out "$job/crashed.jsonl" --bin "$job/crash" \
  --shards 2 --cpus-per-task 1 --wait >"$job/crash.log" 2>&1 || status=$?
sed 's/^/  | /' "$job/crash.log"
[ "$status" -eq 1 ] || fail "submit.sh --wait exited $status on crashed tasks, expected 1"
[ ! -e "$job/crashed.jsonl" ] || fail "the merge wrote a short file"
grep -q 'shard 1 (shard-0001.jsonl, task 1): batch exited 101' "$job/crash.log" ||
  fail "the merge did not name the crashed task 1"

say "merge refuses a shard output that lost a result"
cp -r "$job/merged.jsonl.shards" "$job/lost"
sed -i '1d' "$job/lost/shard-0003.out.jsonl"
status=0
tools/slurm/merge.sh "$job/lost" "$job/lost.jsonl" 2>"$job/lost.err" || status=$?
[ "$status" -eq 1 ] || fail "merge.sh exited $status on a lost result, expected 1"
[ ! -e "$job/lost.jsonl" ] || fail "merge.sh wrote a short file"
if ! grep -q 'shard 3 (shard-0003.jsonl' "$job/lost.err" || ! grep -q 'no result for:' "$job/lost.err"; then
  cat "$job/lost.err" >&2
  fail "merge.sh did not name shard 3 and its lost id"
fi
[ "$(tools/slurm/merge.sh --pending "$job/lost")" = 3 ] || fail "--pending did not list shard 3 alone"

say "submit.sh rejects bad options with exit 2"
expect_2() { # MESSAGE-PART ARGS...
  local want=$1 status=0
  shift
  "$@" >/dev/null 2>"$job/err" || status=$?
  if [ "$status" -ne 2 ] || ! grep -qF -- "$want" "$job/err"; then
    fail "'$*' exited $status with '$(cat "$job/err")', expected 2 naming '$want'"
  fi
}
submit=(tools/slurm/submit.sh --bin "$bin" --out "$job/x.jsonl")
expect_2 "--in $job/none.jsonl: no such file" "${submit[@]}" --in "$job/none.jsonl"
expect_2 "--shards 0: expected a whole number" "${submit[@]}" --in "$job/input.jsonl" --shards 0
expect_2 "--shards 99: more shards than the $setups setups" "${submit[@]}" --in "$job/input.jsonl" --shards 99
expect_2 "--work $job/merged.jsonl.shards: holds the shards of another" \
  "${submit[@]}" --in "$job/input.jsonl" --shards 4 --work "$job/merged.jsonl.shards"
# A PATH with only what submit.sh runs before it looks for sbatch.
mkdir "$job/no-sbatch" && ln -s "$(command -v dirname)" "$job/no-sbatch/"
expect_2 "sbatch: not found on PATH" env PATH="$job/no-sbatch" \
  "$(command -v bash)" "${submit[@]}" --in "$job/input.jsonl"

say "ok: $slurm_version; 8 array tasks over $setups setups merged to $results results, byte-identical to the local run" \
  "(local ${local_s} s, cluster ${cluster_s} s, all $(($(date +%s) - started)) s)"
