#!/usr/bin/env bash
# Merges the shard outputs of a tools/slurm/submit.sh work folder into one results file, the
# lines in the order of the input's ids (each task's `epas-tuner batch` writes in completion
# order) and byte for byte as batch wrote them, so the file equals a local batch run's once
# that is put in input order.
#
#   tools/slurm/merge.sh WORK OUT        # the merge job submit.sh queues runs this
#   tools/slurm/merge.sh --pending WORK  # prints the indices of shards still missing results
#
# It never writes a short file: when any readable input line has no result (a task failed, was
# killed or timed out) it writes nothing, names each such shard with its ids, task status and
# log, and exits 1; rerun submit.sh with the same options to redo just those shards. Lines that
# batch cannot read (not JSON, no id, an id used before) have no result in a local run either:
# they are listed with their input line numbers and the merge exits 2, as batch does, after
# writing every other result. Slurm runs a copy of this script, so it uses nothing beside it.
set -euo pipefail
if [ "${1:-}" = -h ] || [ "${1:-}" = --help ] || [ $# -lt 1 ]; then
  sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'
  if [ $# -ge 1 ]; then exit 0; else exit 2; fi
fi
command -v python3 >/dev/null 2>&1 || { echo "merge.sh: python3: not found on PATH" >&2; exit 2; }

exec python3 - "$@" <<'PY'
import json, os, re, sys

def usage(msg):
    print(f"merge.sh: {msg} (usage: merge.sh WORK OUT | merge.sh --pending WORK)", file=sys.stderr)
    sys.exit(2)

args = sys.argv[1:]
pending_only = bool(args) and args[0] == "--pending"
if pending_only:
    args = args[1:]
if len(args) != (1 if pending_only else 2):
    usage("wrong arguments")
work = args[0]
manifest_path = os.path.join(work, "manifest")
try:
    manifest = dict(l.split("=", 1) for l in open(manifest_path, encoding="utf-8").read().splitlines() if "=" in l)
    n_shards = int(manifest["shards"])
except (OSError, KeyError, ValueError) as e:
    usage(f"{manifest_path}: not a submit.sh work folder ({e})")

def line_id(raw):
    """The id batch reads from an input line, or why it reads none (its rules: blank lines
    are skipped, a line is a JSON object with a non-empty string `id`)."""
    try:
        value = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        return None, "not UTF-8 text"
    except ValueError as e:
        return None, f"not valid JSON: {e}"
    if not isinstance(value, dict):
        return None, "not a JSON object"
    i = value.get("id")
    if not isinstance(i, str) or not i.strip():
        return None, "`id`: expected a non-empty string"
    return i, None

def complete_lines(path):
    """The file's complete lines as bytes (a killed task can leave a torn last line)."""
    try:
        data = open(path, "rb").read()
    except FileNotFoundError:
        return None
    return data.split(b"\n")[:-1]

class Shard:
    def __init__(self, k):
        self.k = k
        self.name = f"shard-{k:04d}"
        base = os.path.join(work, self.name)
        self.log = os.path.join(work, "logs", f"task-{k:04d}.log")
        lines = complete_lines(base + ".jsonl")
        numbers = complete_lines(base + ".lines")
        if lines is None or numbers is None or len(lines) != len(numbers):
            usage(f"{base}.jsonl/.lines: missing or damaged; submit again with a new --work")
        self.input = [(int(n), raw) for n, raw in zip(numbers, lines)]
        # What batch reported unreadable (`error: PATH/shard-0003.jsonl:LINE: why`).
        self.reported = {}
        pattern = re.compile(r"^error: .*" + re.escape(self.name) + r"\.jsonl:(\d+): (.*)$")
        try:
            for text in open(self.log, encoding="utf-8", errors="replace"):
                m = pattern.match(text.rstrip("\n"))
                if m:
                    self.reported[int(m.group(1))] = m.group(2)
        except FileNotFoundError:
            pass
        try:
            self.rc = open(base + ".rc").read().strip()
        except FileNotFoundError:
            self.rc = None
        self.results, self.damaged = {}, []
        for j, raw in enumerate(complete_lines(base + ".out.jsonl") or [], 1):
            i, _ = line_id(raw)
            if i is None:
                self.damaged.append(j)
            else:
                self.results.setdefault(i, raw)
        self.out_path = base + ".out.jsonl"

    def wanted(self):
        """(input line, id or None, why unreadable) of each line, with batch's own verdict
        where its log has one, duplicates within the shard marked as batch marks them."""
        seen = set()
        for j, (n, raw) in enumerate(self.input, 1):
            i, why = line_id(raw)
            if j in self.reported:
                i, why = None, self.reported[j]
            elif i is not None and i in seen:
                i, why = None, f"`id` {json.dumps(i)} is used by an earlier line"
            if i is not None:
                seen.add(i)
            yield n, i, why

shards = [Shard(k) for k in range(n_shards)]

if pending_only:
    print(" ".join(str(s.k) for s in shards
                   if any(i is not None and i not in s.results for _, i, _ in s.wanted())))
    sys.exit(0)

out = args[1]
merged, unreadable, missing, first_line = [], [], {}, {}
for s in shards:
    for n, i, why in s.wanted():
        if i is None:
            unreadable.append((n, why))
        elif i in first_line:
            # An id used in an earlier shard: a local batch run would not evaluate it again.
            unreadable.append((n, f"`id` {json.dumps(i)} is used by an earlier line (line {first_line[i]})"))
        elif i not in s.results:
            first_line[i] = n
            missing.setdefault(s.k, []).append((n, i))
        else:
            first_line[i] = n
            merged.append(s.results[i])
    stray = set(s.results) - {i for _, i, _ in s.wanted() if i is not None}
    if s.damaged or stray:
        missing.setdefault(s.k, [])
        s.problem = (f"{s.out_path}: " +
                     (f"lines {s.damaged} are not result records; " if s.damaged else "") +
                     (f"results for ids {sorted(stray)[:5]} that the shard does not hold" if stray else ""))

if missing:
    total = sum(len(v) for v in missing.values())
    print(f"merge: FAILED: {total} input lines have no result in {len(missing)} of {n_shards} shards; "
          f"{out} not written", file=sys.stderr)
    for k, lost in sorted(missing.items()):
        s = shards[k]
        status = ("never finished (killed, timed out, cancelled or not run)" if s.rc is None
                  else f"batch exited {s.rc}")
        ids = ", ".join(f"{i} (line {n})" for n, i in lost[:10]) + (f", … {len(lost) - 10} more" if len(lost) > 10 else "")
        print(f"  shard {k} ({s.name}.jsonl, task {k}): {status}; log {s.log}", file=sys.stderr)
        if lost:
            print(f"    no result for: {ids}", file=sys.stderr)
        try:
            tail = [t.rstrip() for t in open(s.log, encoding="utf-8", errors="replace") if t.strip()][-3:]
        except FileNotFoundError:
            tail = ["(no log: the task has not run)"]
        for t in tail:
            print(f"    log: {t}", file=sys.stderr)
        if getattr(s, "problem", None):
            print(f"    {s.problem}", file=sys.stderr)
    print("  submit again with the same options to rerun only these shards (finished ids are kept)",
          file=sys.stderr)
    sys.exit(1)

tmp = f"{out}.tmp.{os.getpid()}"
with open(tmp, "wb") as f:
    for raw in merged:
        f.write(raw + b"\n")
    f.flush()
    os.fsync(f.fileno())
os.replace(tmp, out)
errors = sum(1 for raw in merged if json.loads(raw).get("error") is not None)
print(f"merge: {len(merged)} results of {n_shards} shards written to {out} in input order "
      f"({errors} with an error)")
if unreadable:
    print(f"merge: {len(unreadable)} input line{'s' if len(unreadable) != 1 else ''} could not be read, as batch reported them "
          f"(no result, as in a local run):", file=sys.stderr)
    for n, why in sorted(unreadable):
        print(f"  {manifest.get('input', 'input')}:{n}: {why}", file=sys.stderr)
    sys.exit(2)
PY
