#!/usr/bin/env bash
# Cross-checks `simulate --mf4` with an independent MDF4 reader (asammdf from PyPI, in a
# throw-away venv): every channel, unit and sample against the CSV of the same run. When PyPI
# cannot be reached the step says so and succeeds; a mismatch fails it.
# Usage: tools/mdf_crosscheck.sh [path/to/epas-tuner]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-}
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin="${CARGO_TARGET_DIR:-target}/release/epas-tuner"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! python3 -m venv "$work/venv" >/dev/null 2>&1; then
  echo "mdf cross-check skipped: python3 cannot create a venv"; exit 0
fi
if ! "$work/venv/bin/pip" install -q --disable-pip-version-check asammdf==8.8.35 >"$work/pip.log" 2>&1; then
  echo "mdf cross-check skipped: PyPI not reachable ($(tail -1 "$work/pip.log"))"; exit 0
fi
"$bin" simulate --case RS-100-L --csv "$work/run.csv" --mf4 "$work/run.mf4" 2>/dev/null
"$work/venv/bin/python" tools/mdf_crosscheck.py "$work/run.mf4" "$work/run.csv"
