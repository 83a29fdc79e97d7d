#!/usr/bin/env bash
# Regenerates the pictures of docs/guide.md in docs/guide/ (or the folder given as $1):
#   blender-window.png       a real Blender 3.4 window (under Xvfb) on the demo scene, Celbound as the engine,
#                            the viewport in Rendered mode, the Render properties open
#   render-properties.png    the Properties editor, Render tab (Celbound's panels)
#   material-properties.png  the Properties editor, Material tab (the Celbound panel of a figure's material)
#   prune-pass.png           the demo rendered by Celbound in Blender beside its PruneMap pass, coloured in
#                            Blender's compositor (scripts/screenshots_prune_pass.py), with default settings
#                            and with Shadows off / Bounces 0
#   video-exact.png, video-paper.png   frame 120 of the two clips of scripts/video.py
# Needs, beyond scripts/setup.sh: Xvfb (Debian: apt-get install xvfb) and ffmpeg (apt-get install ffmpeg; for
# the video stills). Pictures are downscaled and quantised (Pillow, .venv) to stay small.
#   bash scripts/screenshots.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=${1:-docs/guide}
WORK=$ROOT/build/screenshots
BLENDER=${BLENDER:-blender}
for tool in "$BLENDER" Xvfb ffmpeg; do
  command -v "$tool" >/dev/null || { echo "screenshots: $tool is missing (Debian: apt-get install" \
    "$( [ "$tool" = Xvfb ] && echo xvfb || echo "$tool" ))" >&2; exit 2; }
done
rm -rf "$WORK" && mkdir -p "$WORK" "$OUT"

echo "screenshots: the demo scene (.blend) and its render"
bash scripts/blender_run.sh --python scripts/blender_demo.py -- --output "$WORK/demo.png" --width 640 \
  --height 360 --save-blend "$WORK/demo.blend" > "$WORK/demo.log" 2>&1 || { cat "$WORK/demo.log"; exit 1; }
echo "screenshots: the PruneMap pass through the compositor"
for variant in default no-rays; do
  extra=(); [ "$variant" = no-rays ] && extra=(--no-rays)
  bash scripts/blender_run.sh "$WORK/demo.blend" --python scripts/screenshots_prune_pass.py -- \
    --output "$WORK/prune-$variant.png" "${extra[@]}" > "$WORK/prune-$variant.log" 2>&1 ||
    { cat "$WORK/prune-$variant.log"; exit 1; }
done

echo "screenshots: Blender's window under Xvfb"
DISPLAY_NUM=""
for n in $(seq 90 120); do
  [ -e "/tmp/.X$n-lock" ] || [ -e "/tmp/.X11-unix/X$n" ] || { DISPLAY_NUM=$n; break; }
done
[ -n "$DISPLAY_NUM" ] || { echo "screenshots: no free X display" >&2; exit 1; }
Xvfb ":$DISPLAY_NUM" -screen 0 1920x1440x24 -nolisten tcp > "$WORK/xvfb.log" 2>&1 &
XVFB_PID=$!
trap 'kill "$XVFB_PID" 2>/dev/null || true' EXIT
sleep 2
# The same add-on and core links as scripts/blender_run.sh (which made them above), but with a window.
DISPLAY=":$DISPLAY_NUM" BLENDER_USER_SCRIPTS="$ROOT/build/blender-user/scripts" \
  PYTHONPATH="$ROOT/build/blender-user/python${PYTHONPATH:+:$PYTHONPATH}" \
  timeout 300 "$BLENDER" --factory-startup --window-geometry 0 0 1920 1440 --addons celbound_blender \
  "$WORK/demo.blend" --python scripts/screenshots.py -- --out "$WORK" > "$WORK/blender-ui.log" 2>&1 ||
  { cat "$WORK/blender-ui.log"; exit 1; }
kill "$XVFB_PID" 2>/dev/null || true

echo "screenshots: stills of the video (frame 120)"
.venv/bin/python scripts/video.py --output "$WORK/video.mp4" --frames 120 --width 480 --height 270 \
  --png-dir "$WORK/video" > "$WORK/video.log" 2>&1 || { cat "$WORK/video.log"; exit 1; }

echo "screenshots: downscaling and quantising into $OUT"
.venv/bin/python - "$WORK" "$OUT" <<'EOF'
import os, sys
import numpy as np
from PIL import Image, ImageDraw, ImageFont

work, out = sys.argv[1:3]
try:
    font = ImageFont.truetype("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", 15)
except OSError:
    font = ImageFont.load_default(15)


def save(im, name, colours=256):
    path = os.path.join(out, name)
    im.convert("RGB").quantize(colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
        path, optimize=True)
    print(f"  {path}: {im.size[0]}x{im.size[1]}, {os.path.getsize(path) // 1024} KB")


def trim_bottom(im):
    """Drops the empty editor background below the last panel."""
    a = np.asarray(im.convert("RGB")).astype(int)[:-8, 40:]  # right of the tab column, above the border
    rows = np.nonzero((np.abs(a - a[-1:, :, :]).sum(axis=2) > 0).any(axis=1))[0]
    return im.crop((0, 0, im.size[0], min(im.size[1], rows[-1] + 12))) if len(rows) else im


window = Image.open(os.path.join(work, "blender-window.png"))
save(window.resize((window.size[0] * 2 // 3, window.size[1] * 2 // 3), Image.LANCZOS), "blender-window.png")
save(trim_bottom(Image.open(os.path.join(work, "render-properties.png"))), "render-properties.png")
save(trim_bottom(Image.open(os.path.join(work, "material-properties.png"))), "material-properties.png")

w, h, title = 480, 270, 24
panels = [("Celbound render (Blender 3.4)", "demo.png"), ("PruneMap: default settings", "prune-default.png"),
          ("PruneMap: Shadows off, Bounces 0", "prune-no-rays.png")]
legend_h = 24
sheet = Image.new("RGB", (3 * w + 8, title + h + legend_h), (24, 24, 24))
draw = ImageDraw.Draw(sheet)
for i, (label, name) in enumerate(panels):
    panel = Image.open(os.path.join(work, name)).convert("RGB").resize((w, h), Image.LANCZOS)
    sheet.paste(panel, (i * (w + 4), title))
    draw.text((i * (w + 4) + 4, 3), label, font=font, fill=(235, 235, 235))
x = 4
for rgb, label in (((63, 203, 108), "0 pruned node"), ((124, 179, 249), "1 refined, no rays"),
                   ((249, 231, 89), "2 shadow rays"), ((237, 108, 89), "3 bounce rays"),
                   ((39, 39, 39), "-1 background")):
    y = title + h + 4
    draw.rectangle((x, y, x + 15, y + 15), fill=rgb, outline=(200, 200, 200))
    draw.text((x + 20, y - 1), label, font=font, fill=(235, 235, 235))
    x += 40 + int(draw.textlength(label, font=font))
save(sheet, "prune-pass.png")
save(Image.open(os.path.join(work, "video", "pan-0120.png")), "video-exact.png")
save(Image.open(os.path.join(work, "video", "pan-paper-0120.png")), "video-paper.png")
EOF
echo "screenshots: done"
