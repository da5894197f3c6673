#!/usr/bin/env bash
# Shows that two builds give byte-identical results (a refactor that changes no behaviour):
#   - `evaluate --json` (less its wall time) on presets/sedan.json and on three edited presets:
#     the BST as a table, the steering column on, the front tyres from a .tir file;
#   - the default three-step study's tuned preset and history (`optimise`);
#   - a `batch` output of four setups (its lines sorted: they come in the order evaluations end).
# usage: tools/same_output.sh OLD_BIN NEW_BIN
# Exit 0 when every output is the same, 1 when one differs (each difference is named), 2 on
# bad arguments. Needs python3 (to edit the presets and drop the timing field).
set -euo pipefail
if [ $# -ne 2 ] || [ ! -x "$1" ] || [ ! -x "$2" ]; then
  echo "usage: $0 OLD_BIN NEW_BIN (two executable epas-tuner builds)" >&2
  exit 2
fi
OLD=$(realpath "$1"); NEW=$(realpath "$2")
cd "$(dirname "$0")/.."
ROOT=$(pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

# The edited presets, written next to each other so a relative .tir path would resolve; the
# .tir is given absolute, so the presets can live anywhere.
python3 - "$ROOT" "$WORK" <<'EOF'
import json, sys
root, work = sys.argv[1], sys.argv[2]
base = json.load(open(f"{root}/presets/sedan.json"))
def edited(name, change):
    p = json.loads(json.dumps(base))
    change(p)
    json.dump(p, open(f"{work}/{name}.json", "w"), indent=2)
def table_bst(p): p["ecu"]["bst"]["form"] = "table"
def column_on(p): p["steering"]["column"]["enabled"] = True
def tir_front(p): p["tyres"]["front"] = {"tir_file": f"{root}/presets/tyres/Sedan_Pac02Tire.tir"}
edited("sedan", lambda p: None)
edited("table_bst", table_bst)
edited("column_on", column_on)
edited("tir_front", tir_front)
with open(f"{work}/batch.jsonl", "w") as f:
    for i, (path, v) in enumerate([("ecu.active_damping.gain", 1.5), ("ecu.bst.gain", 0.8),
                                   ("ecu.friction_compensation.gain", 0.5),
                                   ("steering.torsion_bar_stiffness_nm_per_deg", 2.5)]):
        f.write(json.dumps({"id": f"s{i}", "set": {path: v}}) + "\n")
EOF

# Drops the one field that is a measurement, not a result: evaluate's wall time.
untimed() {
  python3 -c 'import json,sys; d=json.load(sys.stdin); d.pop("timing",None); print(json.dumps(d,sort_keys=True))'
}

run_both() { # NAME, then the arguments after the binary; writes WORK/NAME.{old,new}
  local name=$1; shift
  for side in old new; do
    local bin=$OLD; [ "$side" = new ] && bin=$NEW
    "$bin" --quiet "$@" > "$WORK/$name.$side.raw"
  done
}

differ=0
same() { # NAME FILE_OLD FILE_NEW
  if cmp -s "$2" "$3"; then
    echo "same     $1"
  else
    echo "DIFFERS  $1 ($2 vs $3)"
    differ=1
  fi
}

for preset in sedan table_bst column_on tir_front; do
  run_both "evaluate-$preset" evaluate --preset "$WORK/$preset.json" --json
  for side in old new; do untimed < "$WORK/evaluate-$preset.$side.raw" > "$WORK/evaluate-$preset.$side"; done
  same "evaluate --json $preset" "$WORK/evaluate-$preset.old" "$WORK/evaluate-$preset.new"
done

for side in old new; do
  bin=$OLD; [ "$side" = new ] && bin=$NEW
  "$bin" --quiet optimise --preset "$WORK/sedan.json" --out "$WORK/tuned.$side.json" > /dev/null
  "$bin" --quiet batch --preset "$WORK/sedan.json" --in "$WORK/batch.jsonl" --out "$WORK/batch.$side.jsonl" --threads 2
done
same "optimise tuned preset" "$WORK/tuned.old.json" "$WORK/tuned.new.json"
same "optimise history" "$WORK/tuned.old.history.json" "$WORK/tuned.new.history.json"
# A batch writes each record as its evaluation ends, so the line order follows the threads:
# compared sorted (each line starts with its id).
for side in old new; do sort "$WORK/batch.$side.jsonl" > "$WORK/batch.$side.sorted"; done
same "batch output (sorted by id)" "$WORK/batch.old.sorted" "$WORK/batch.new.sorted"
exit $differ
