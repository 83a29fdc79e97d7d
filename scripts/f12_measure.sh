#!/usr/bin/env bash
# F12 in a real Blender window (Debian's Blender 3.4 under Xvfb, software GL), issue #18:
#   bash scripts/f12_measure.sh [OUT_DIR]     (default build/f12-measure)
# 100 subdivided Suzannes at 1920x1080: time from F12 to the first finished tiles in the render window,
# the number of partial writes, the time to the complete image, and Esc (a real key press, xdotool) during
# the export -> the time until the render stopped; then a render stopped at its first partial write, and
# what its render result kept. Writes OUT_DIR/f12.json, f12.log, render-window-01..12.png (the X
# screen every second from the first partial write on) and cancelled.exr. Needs Xvfb, xdotool
# and ImageMagick's import. Extra arguments go to scripts/f12_measure.py (--phases, --esc-at, --no-3d-view).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-build/f12-measure}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
CELBOUND_WINDOW=1 CELBOUND_MEASURE_DELAY=${CELBOUND_MEASURE_DELAY:-15} timeout 900 xvfb-run -a -s "-screen 0 1640x1000x24" \
  bash scripts/blender_run.sh --python scripts/f12_measure.py -- \
  --output "$OUT/f12.json" --screenshot "$OUT/render-window.png" "${@:2}" \
  > "$OUT/f12.log" 2>&1 || true
grep -h "^f12_measure:\|Error\|Traceback" "$OUT/f12.log" | cut -c1-3000 || true
