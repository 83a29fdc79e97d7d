"""Debian's ``blender`` binary (3.4) through scripts/blender_run.sh: ``-b --factory-startup --addons
celbound_blender FILE -E CELBOUND -f 1`` (and ``-a``), and the demo command at a small resolution."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path


from .conftest import ROOT, needs_blender, run_blender

pytestmark = needs_blender

MAKE_SCENE = """
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=False)
scene = bpy.context.scene
scene.render.engine = "CELBOUND"
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 48, 100
scene.frame_start, scene.frame_end = 1, 2
if "{kind}" == "bad":
    me = bpy.data.meshes.new("Broken")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (float("nan"), 1, 0)], [], [(0, 1, 2)])
    scene.collection.objects.link(bpy.data.objects.new("Broken", me))
bpy.ops.wm.save_as_mainfile(filepath=r"{path}")
"""


def make_blend(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / f"{kind}.blend"
    script = tmp_path / f"make_{kind}.py"
    script.write_text(MAKE_SCENE.format(kind=kind, path=path))
    proc = run_blender(["--python", str(script)])
    assert path.exists(), proc.stdout + proc.stderr
    return path


def png_size_and_colors(path: Path) -> tuple[tuple[int, int], int]:
    """(width, height) and the number of distinct colours (8-bit RGB/RGBA, non-interlaced)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h, channels = 8, b"", 0, 0, 4
    while pos < len(data):
        n, tag = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + n]
        if tag == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            channels = {2: 3, 6: 4}[ctype]
            assert depth == 8
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * channels
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            p = {0: 0, 1: a, 2: b, 3: (a + b) // 2}.get(f)
            if p is None:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            line[i] = (line[i] + p) & 255
        rows.append(bytes(line))
        prev = line
    colors = {row[i : i + 3] for row in rows for i in range(0, stride, channels)}
    return (w, h), len(colors)


def test_render_frame_writes_png(tmp_path):
    blend = make_blend(tmp_path, "good")
    proc = run_blender(
        [str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "frame_####"), "-F", "PNG", "-f", "1"]
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    png = tmp_path / "frame_0001.png"
    assert png.exists(), proc.stdout
    size, colors = png_size_and_colors(png)
    assert size == (64, 48) and colors >= 3


def test_render_animation(tmp_path):
    blend = make_blend(tmp_path, "good")
    proc = run_blender([str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "anim_####"), "-F", "PNG", "-a"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "anim_0001.png").exists() and (tmp_path / "anim_0002.png").exists()


def test_bad_scene_exits_nonzero_with_message(tmp_path):
    blend = make_blend(tmp_path, "bad")
    proc = run_blender(
        [str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "bad_####"), "-F", "PNG", "-f", "1"]
    )
    assert proc.returncode != 0
    assert "Celbound: mesh 'Broken': vertex positions are not finite" in proc.stdout + proc.stderr


def test_demo_command(tmp_path):
    out = tmp_path / "demo.png"
    proc = run_blender(
        [
            "--python",
            str(ROOT / "scripts" / "blender_demo.py"),
            "--",
            "--output",
            str(out),
            "--width",
            "160",
            "--height",
            "90",
        ]
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Celbound statistics" in proc.stdout and "rays_primary" in proc.stdout
    size, colors = png_size_and_colors(out)
    assert size == (160, 90)
    assert colors >= 12, colors  # figures, ground, sky, shades, outlines
