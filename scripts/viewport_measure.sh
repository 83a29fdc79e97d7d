#!/usr/bin/env bash
# The viewport's responsiveness in a real Blender window (Debian's Blender 3.4 under Xvfb, software GL):
#   bash scripts/viewport_measure.sh [OUT_DIR]     (default build/viewport-measure)
# For the default cube and 100 subdivided Suzannes: the longest UI stall (20 ms heartbeat timer) during a
# 20-step orbit, time to the first image and to full resolution after a view change, and moving one object.
# Writes OUT_DIR/{cube,suzannes}.json and .png (screenshots). Needs Xvfb.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-build/viewport-measure}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
# A 1640x1000 screen: the 3D view, maximised, has a region of about 1640x950.
# SCENES="cube" and SHADING=SOLID (the same orbit without Celbound: the window's own stalls) select runs.
SHADING=${SHADING:-RENDERED}
for scene in ${SCENES:-cube suzannes}; do
  CELBOUND_WINDOW=1 CELBOUND_MEASURE_DELAY=${CELBOUND_MEASURE_DELAY:-15} timeout 600 xvfb-run -a -s "-screen 0 1640x1000x24" \
    bash scripts/blender_run.sh --python scripts/viewport_measure.py -- \
    --scene "$scene" --shading "$SHADING" --output "$OUT/$scene.json" --screenshot "$OUT/$scene.png" \
    > "$OUT/$scene.log" 2>&1 || true
  grep -h "^viewport_measure:\|Error\|Traceback" "$OUT/$scene.log" | cut -c1-2000 || true
done
