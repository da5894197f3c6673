#!/usr/bin/env bash
# GUI stress on the real window (issue 10 item 8): 200 rapid slider changes by the mouse under
# Xvfb; prints the process RSS after the start-up evaluation, after 10 and after 200 changes
# (each settled), and takes a screenshot at the end.
# usage: tools/gui_stress.sh BINARY OUT.png
# Needs: xvfb xauth imagemagick xdotool
set -euo pipefail
BIN=$1; OUT=$2
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/xdg-runtime}; mkdir -p "$XDG_RUNTIME_DIR"; chmod 700 "$XDG_RUNTIME_DIR"
export WGPU_BACKEND=gl
export XDG_CONFIG_HOME=$(mktemp -d) XDG_DATA_HOME=$(mktemp -d)
unset WAYLAND_DISPLAY
xvfb-run -a -s "-screen 0 1680x1050x24 -nolisten tcp" bash -c '
  set -euo pipefail
  "$0" & APP=$!
  WID=$(xdotool search --sync --name "epas-tuner" | head -n 1)
  rss() { awk "/VmRSS/ {print \$2}" /proc/$APP/status; }
  sleep 25
  echo "rss_kib_start $(rss)"
  # The active-damping gain slider (window 1600x1000 at the origin): drag its handle.
  eval $(xdotool getwindowgeometry --shell "$WID")
  SX=$((X + 60)); SY=$((Y + 708))
  xdotool mousemove $SX $SY mousedown 1
  drag() { for i in $(seq 1 "$1"); do
      xdotool mousemove_relative -- $(( (i % 2) * 2 - 1 )) 0; sleep 0.02; done; }
  drag 10; sleep 8; echo "rss_kib_after_10 $(rss)"
  drag 190; xdotool mouseup 1; sleep 15; echo "rss_kib_after_200 $(rss)"
  import -window "$WID" "$1"
  kill "$APP"; wait "$APP" 2>/dev/null || true
' "$BIN" "$OUT"
