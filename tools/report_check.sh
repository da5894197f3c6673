#!/usr/bin/env bash
# Renders the HTML report of `epas-tuner check --report` in headless Chromium (Debian's
# chromium) and checks the screenshot is not blank: the checked setup's series colour, the
# target bands' green and the failure red must each cover a share of the page, as drawn plots
# do. Needs chromium and ImageMagick (`.ci/run` installs both).
#
#   tools/report_check.sh BIN [OUT.png]     # OUT.png keeps the screenshot (assets/report.png)
#
# The checked setup is the default car with twice the active damping, its baseline the default
# car, so the report shows both loops, moved metrics and failures.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:?usage: tools/report_check.sh BIN [OUT.png]}
keep=${2:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

python3 - "$work/damping2.json" <<'PY'
import json, sys
preset = json.load(open("presets/sedan.json"))
preset["ecu"]["active_damping"]["gain"] *= 2
preset["name"] = "MidSedan-1800, active damping x2"
json.dump(preset, open(sys.argv[1], "w"), indent=1)
PY
# The gate fails on this setup (exit 3); anything else is a broken run.
status=0
"$bin" check --preset "$work/damping2.json" --baseline presets/sedan.json \
  --report "$work/report" --quiet > "$work/verdict.txt" || status=$?
if [ "$status" -ne 3 ]; then
  echo "report check: check exited $status, expected 3" >&2
  cat "$work/verdict.txt" >&2
  exit 1
fi

chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$work/chromium" --hide-scrollbars --window-size=1200,1800 \
  --screenshot="$work/report.png" "file://$work/report/index.html" 2> "$work/chromium.log" || {
  echo "report check: chromium failed" >&2
  cat "$work/chromium.log" >&2
  exit 1
}

# The share of the page's pixels within 10 % of a colour.
share() {
  convert "$work/report.png" -alpha off -fuzz 10% -fill black -opaque "$1" \
    -fill white +opaque black -colorspace Gray -format '%[fx:1-mean]' info:
}
size=$(identify -format '%wx%h' "$work/report.png")
series=$(share '#1f77b4')
bands=$(share '#cae7ca')
failures=$(share '#d62728')
ink=$(convert "$work/report.png" -alpha off -colorspace Gray -threshold 97% -format '%[fx:1-mean]' info:)
echo "report check: ${size} screenshot; drawn ${ink} of the page, series colour ${series}, target bands ${bands}, failure red ${failures}"
awk -v ink="$ink" -v s="$series" -v b="$bands" -v f="$failures" 'BEGIN {
  ok = (ink > 0.05 && s > 0.002 && b > 0.005 && f > 0.0002)
  if (!ok) { print "report check: the rendered report looks blank (limits: page 0.05, series 0.002, bands 0.005, red 0.0002)" > "/dev/stderr"; exit 1 }
}'
if [ -n "$keep" ]; then
  cp "$work/report.png" "$keep"
  echo "report check: screenshot written to $keep"
fi
echo "report check passed"
