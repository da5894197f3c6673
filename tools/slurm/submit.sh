#!/usr/bin/env bash
# Runs one `epas-tuner batch` input on a Slurm cluster: splits the JSON Lines input into shards
# in a work folder, submits one job array (one task per shard, each running `epas-tuner batch`
# on its shard with --cpus-per-task threads) and a merge job that waits for the whole array
# (afterany, so it always reports: a failed task is named by the merge, never left as a
# dependency that silently never runs) and writes the results in the input's order.
#
# Slurm costs about a second per task, so a task should hold many setups: by default every
# shard gets at least 50 lines (--lines-per-shard), or give the count with --shards.
#
# Rerunning the same command reuses the work folder: only the shards that still miss results
# are submitted again, and `epas-tuner batch` skips the ids a shard's output already holds.
set -euo pipefail

usage() {
  cat <<'EOF'
Usage: tools/slurm/submit.sh --in FILE.jsonl --out FILE.jsonl [options]

Splits a batch input into shards, submits a Slurm job array that runs
`epas-tuner batch` on each shard, and a merge job that writes all results to
--out in the input's order (see tools/slurm/merge.sh).

Options:
  --in FILE              batch input, JSON Lines (required)
  --out FILE             merged results, JSON Lines (required)
  --preset FILE          base preset the `set` lines patch (default: the embedded one)
  --bin PATH             the epas-tuner binary the tasks run; must be reachable from the
                         compute nodes (default: $EPAS_TUNER_BIN, else epas-tuner on PATH)
  --shards N             number of array tasks (default: lines / --lines-per-shard)
  --lines-per-shard N    smallest shard when --shards is not given (default 50)
  --cpus-per-task N      CPUs of each task, also its --threads (default 4)
  --max-running N        at most N tasks at once (sbatch --array=...%N)
  --work DIR             shards, their outputs and logs (default: OUT.shards); must be on
                         a file system the compute nodes share
  --partition NAME       sbatch --partition for both jobs
  --time LIMIT           sbatch --time of each array task, e.g. 2:00:00
  --sbatch-arg ARG       one more sbatch argument for both jobs (repeatable),
                         e.g. --sbatch-arg=--account=chassis
  --no-merge-job         submit only the array; run tools/slurm/merge.sh WORK OUT yourself
  --wait                 wait for the merge job and exit with its status
                         (0 all results merged, 1 results missing, 2 unreadable input lines)
  -h, --help             this help

Exit codes: 0 submitted (or, with --wait, merged), 1 sbatch or the jobs failed,
2 bad options or input (the message names the option and value).

Example:
  tools/slurm/submit.sh --in doe.jsonl --out doe.results.jsonl \
    --preset presets/sedan.json --cpus-per-task 8 --time 1:00:00 --wait
EOF
}

die() { # exit 2 with a message naming the option or file
  echo "submit.sh: $*" >&2
  exit 2
}

here=$(cd "$(dirname "$0")" && pwd)
input='' out='' preset='' bin=${EPAS_TUNER_BIN:-} shards='' per_shard=50 cpus=4
max_running='' work='' partition='' time_limit='' merge_job=1 wait_merge=0
extra=()

# Accepts both `--opt value` and `--opt=value`.
while [ $# -gt 0 ]; do
  opt=$1
  case $opt in
    -h | --help) usage; exit 0 ;;
    --no-merge-job) merge_job=0; shift; continue ;;
    --wait) wait_merge=1; shift; continue ;;
    --*=*) val=${opt#*=}; opt=${opt%%=*}; shift ;;
    --*)
      [ $# -ge 2 ] || die "$opt: needs a value (see --help)"
      val=$2; shift 2 ;;
    *) die "unexpected argument '$opt' (see --help)" ;;
  esac
  case $opt in
    --in) input=$val ;;
    --out) out=$val ;;
    --preset) preset=$val ;;
    --bin) bin=$val ;;
    --shards) shards=$val ;;
    --lines-per-shard) per_shard=$val ;;
    --cpus-per-task) cpus=$val ;;
    --max-running) max_running=$val ;;
    --work) work=$val ;;
    --partition) partition=$val ;;
    --time) time_limit=$val ;;
    --sbatch-arg) extra+=("$val") ;;
    *) die "unknown option $opt (see --help)" ;;
  esac
done

positive() { # OPTION VALUE: a whole number >= 1, else exit 2 naming both
  if ! [[ $2 =~ ^[0-9]+$ ]] || [ "$((10#$2))" -lt 1 ]; then
    die "$1 $2: expected a whole number >= 1"
  fi
}

[ -n "$input" ] || die "--in FILE.jsonl is required (see --help)"
[ -n "$out" ] || die "--out FILE.jsonl is required (see --help)"
[ -f "$input" ] || die "--in $input: no such file"
[ -r "$input" ] || die "--in $input: cannot read"
[ -z "$preset" ] || [ -f "$preset" ] || die "--preset $preset: no such file"
[ -z "$shards" ] || positive --shards "$shards"
positive --lines-per-shard "$per_shard"
positive --cpus-per-task "$cpus"
[ -z "$max_running" ] || positive --max-running "$max_running"
command -v sbatch >/dev/null 2>&1 ||
  die "sbatch: not found on PATH; run this on a Slurm login node (or load its module)"
command -v python3 >/dev/null 2>&1 || die "python3: not found on PATH; the merge step needs it"

# The tasks run elsewhere, maybe in another folder: every path they see is absolute.
abspath() { (cd "$(dirname "$1")" && printf '%s/%s\n' "$(pwd -P)" "$(basename "$1")"); }
if [ -z "$bin" ]; then
  bin=$(command -v epas-tuner 2>/dev/null) ||
    die "--bin: no epas-tuner on PATH and EPAS_TUNER_BIN is not set; give --bin PATH"
fi
if [ ! -f "$bin" ] || [ ! -x "$bin" ]; then die "--bin $bin: not an executable file"; fi
bin=$(abspath "$bin")
input=$(abspath "$input")
[ -d "$(dirname "$out")" ] || die "--out $out: its folder does not exist"
out=$(abspath "$out")
[ -z "$preset" ] || preset=$(abspath "$preset")

# Blank lines are no setups (batch skips them too); the shards hold only the others.
lines=$(LC_ALL=C awk '!/^[[:space:]]*$/ { n++ } END { print n + 0 }' "$input")
[ "$lines" -ge 1 ] || die "--in $input: no setups (every line is blank)"

# A whole-preset line's relative .tir path resolves against its input file's folder, which for
# a shard is the work folder: refuse rather than evaluate a different tyre (or fail each line).
bad_tir=$(LC_ALL=C awk '/"preset"/ && /"[^"\/][^"]*\.tir"/ { print NR; exit }' "$input")
[ -z "$bad_tir" ] || die "--in $input:$bad_tir: a whole-preset line names a relative .tir file," \
  "which a shard would resolve against --work; make the path absolute"

# An array index runs from 0 to MaxArraySize - 1 (1001 unless the cluster says otherwise).
max_array=$(scontrol show config 2>/dev/null | awk '$1 == "MaxArraySize" { print $3 }') || true
[[ ${max_array:-} =~ ^[0-9]+$ ]] || max_array=1001
if [ -z "$shards" ]; then
  shards=$((lines / per_shard))
  [ "$shards" -ge 1 ] || shards=1
  [ "$shards" -le "$max_array" ] || shards=$max_array
else
  shards=$((10#$shards))
  [ "$shards" -le "$lines" ] || die "--shards $shards: more shards than the $lines setups of $input"
  [ "$shards" -le "$max_array" ] || die "--shards $shards: above this cluster's MaxArraySize $max_array"
fi

work=${work:-$out.shards}
mkdir -p "$work/logs" || die "--work $work: cannot create it"
work=$(cd "$work" && pwd -P)

# The manifest ties a work folder to one input and split, so a rerun resumes it and a different
# input cannot be mixed with an old one's outputs.
sum=$(sha256sum "$input" | cut -d' ' -f1)
manifest="input=$input
sha256=$sum
setups=$lines
shards=$shards
preset=$preset"
if [ -f "$work/manifest" ]; then
  [ "$(cat "$work/manifest")" = "$manifest" ] ||
    die "--work $work: holds the shards of another input, shard count or preset" \
      "(see $work/manifest); remove it or give another --work"
  echo "submit: reusing $work (its shards' finished results are kept)"
else
  # Contiguous shards of near-equal size: setup k (0-based) goes to shard floor(k * N / L).
  # Each shard's .lines file holds the input line number of each of its lines, so the merge
  # can name input lines in its messages.
  LC_ALL=C awk -v n="$shards" -v total="$lines" -v dir="$work" '
    /^[[:space:]]*$/ { next }
    {
      s = int(k * n / total); k++
      f = sprintf("%s/shard-%04d", dir, s)
      print > (f ".jsonl"); print NR > (f ".lines")
    }' "$input"
  printf '%s\n' "$manifest" > "$work/manifest"
  echo "submit: $lines setups of $input in $shards shards under $work"
fi

common=() # sbatch options of both jobs
[ -z "$partition" ] || common+=(--partition "$partition")
common+=("${extra[@]}")

# Only the shards still missing results (all of them on a first run).
pending=$("$here/merge.sh" --pending "$work") || exit 1
if [ -z "$pending" ]; then
  echo "submit: every shard already has all its results"
  array_id=''
else
  n_pending=$(wc -w <<<"$pending")
  indices=$(tr ' ' ',' <<<"$pending")
  [ -z "$max_running" ] || indices="$indices%$max_running"
  task_args=(--parsable --job-name=epas-batch --array="$indices" --cpus-per-task="$cpus"
    --output="$work/logs/task-%4a.log" --chdir="$work")
  [ -z "$time_limit" ] || task_args+=(--time "$time_limit")
  array_id=$(sbatch "${task_args[@]}" "${common[@]}" "$here/task.sh" "$work" "$bin" "$preset") || {
    echo "submit: sbatch refused the array (its message is above)" >&2
    exit 1
  }
  array_id=${array_id%%;*} # --parsable prints JOBID[;CLUSTER]
  echo "submit: job array $array_id, $n_pending task$([ "$n_pending" -eq 1 ] || echo s) of $cpus CPUs (logs: $work/logs/task-NNNN.log)"
fi

if [ "$merge_job" -eq 0 ]; then
  echo "submit: when the array has finished: $here/merge.sh $work $out"
  exit 0
fi
merge_args=(--parsable --job-name=epas-merge --cpus-per-task=1 --output="$work/logs/merge.log"
  --chdir="$work")
[ -z "$array_id" ] || merge_args+=(--dependency="afterany:$array_id")
[ "$wait_merge" -eq 0 ] || merge_args+=(--wait)
status=0
merge_id=$(sbatch "${merge_args[@]}" "${common[@]}" "$here/merge.sh" "$work" "$out") || status=$?
merge_id=${merge_id%%;*}
if [ "$wait_merge" -eq 0 ]; then
  [ "$status" -eq 0 ] || { echo "submit: sbatch refused the merge job" >&2; exit 1; }
  echo "submit: merge job $merge_id writes $out when the array ends (log: $work/logs/merge.log)"
  exit 0
fi
# With --wait, sbatch exits with the merge job's status; a merge job that never ran (cancelled)
# also exits 0, so its state decides too.
cat "$work/logs/merge.log" 2>/dev/null || true
state=$(scontrol show job -o "$merge_id" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2) || true
if [ "$status" -eq 0 ] && [ -n "$state" ] && [ "$state" != COMPLETED ]; then
  echo "submit: merge job $merge_id ended $state without merging; run $here/merge.sh $work $out" >&2
  exit 1
fi
exit "$status"
