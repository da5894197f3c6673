#!/usr/bin/env bash
# Cross-check of the DCM export with an independent reader: dcmReader from PyPI, pinned, in a
# throw-away venv. Exports the default preset with the release binary and compares every
# value and axis with presets/sedan.json (tools/dcm_crosscheck.py).
#
# Exit 0 when they match, or with "dcm cross-check skipped: PyPI not reachable (...)" when the
# registry cannot be reached; non-zero on any mismatch or a failure of its own.
#
#   bash tools/dcm_crosscheck.sh              # builds the release binary (no GUI) first
#   EPAS_TUNER_BIN=path/to/epas-tuner bash tools/dcm_crosscheck.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# The version whose source was read and whose parse of the export was verified: its syntax
# (KONSERVIERUNG_FORMAT first, END at column 0 in FUNKTIONEN, one ST/Y per row) is what the
# export is checked against. Another version may parse differently.
DCMREADER_VERSION=0.5.1

work=$(mktemp -d "${TMPDIR:-/tmp}/epas-dcm-crosscheck.XXXXXX")
trap 'rm -rf "$work"' EXIT

if ! python3 -m venv "$work/venv" >"$work/venv.log" 2>&1; then
  echo "dcm cross-check skipped: no python3 with venv ($(head -c 160 "$work/venv.log" | tr '\n' ' '))"
  exit 0
fi
pip=("$work/venv/bin/pip" --disable-pip-version-check --retries 1 --timeout 20)
# Is the registry there at all? Only then is a failed install a failure of this check.
if ! "${pip[@]}" download --quiet --no-deps --dest "$work/probe" "dcmReader==$DCMREADER_VERSION" \
  >"$work/pip.log" 2>&1; then
  reason=$({ grep "^ERROR" "$work/pip.log" || grep -i "warning" "$work/pip.log" || true; } | tail -n1 | cut -c1-160)
  echo "dcm cross-check skipped: PyPI not reachable (${reason:-pip download failed})"
  exit 0
fi
"${pip[@]}" install --quiet --no-index --find-links "$work/probe" "dcmReader==$DCMREADER_VERSION"

bin=${EPAS_TUNER_BIN:-}
if [[ -z $bin ]]; then
  # The headless core: the GUI stack takes minutes to compile and plays no part here.
  cargo build --quiet --release --locked --no-default-features --bin epas-tuner
  target=$(cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
  bin="$target/release/epas-tuner"
fi

# No --preset: the embedded default, which is presets/sedan.json.
"$bin" dcm export --out "$work/sedan.dcm" >/dev/null
"$work/venv/bin/python" tools/dcm_crosscheck.py --dcm "$work/sedan.dcm" --preset presets/sedan.json
