"""Helpers for the Blender tests. bpy is a process-wide singleton, so every bpy test runs its scene in a fresh
``python`` subprocess (:func:`run_bpy`); Debian's ``blender`` binary runs through scripts/blender_run.sh."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
HAS_BPY = importlib.util.find_spec("bpy") is not None
BLENDER = os.environ.get("BLENDER", "blender")
HAS_BLENDER = shutil.which(BLENDER) is not None

needs_bpy = pytest.mark.skipif(
    not HAS_BPY, reason="the bpy wheel is not installed (scripts/setup.sh installs it)"
)
needs_blender = pytest.mark.skipif(
    not HAS_BLENDER, reason=f"no Blender binary {BLENDER!r} (scripts/setup.sh installs Debian's)"
)


def mask_iou(a, b) -> float:
    """Intersection over union of two boolean masks (1.0 when both are empty): how masks rendered by
    Celbound and by Cycles are compared."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    return float((a & b).sum() / max(1, (a | b).sum()))


def run_bpy(body: str, tmp_path: Path, timeout: float = 300) -> dict:
    """Runs ``body`` in a fresh Python with bpy and the add-on registered (see bpy_helpers.py); the body
    fills the dict ``out``, which comes back as JSON."""
    script = tmp_path / "bpy_test_script.py"
    result_file = tmp_path / "bpy_test_result.json"
    script.write_text(
        "import sys\n"
        f"sys.path[:0] = [{str(HERE)!r}, {str(ROOT / 'addon')!r}]\n"
        "from bpy_helpers import *\n"
        "out = {}\n"
        "try:\n" + textwrap.indent(textwrap.dedent(body), "    ") + "\n"
        "finally:\n"
        f"    finish(out, {str(result_file)!r})\n"
    )
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=timeout
    )
    if not result_file.exists():
        raise AssertionError(
            f"bpy subprocess died (rc {proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
        )
    data = json.loads(result_file.read_text())
    if "exception" in data:
        raise AssertionError(f"bpy script failed:\n{data['exception']}\n--- output:\n{proc.stdout[-3000:]}")
    return data


def run_blender(args: list[str], timeout: float = 300) -> subprocess.CompletedProcess:
    """``blender -b --factory-startup --addons celbound_blender ARGS`` with the add-on from this checkout."""
    env = dict(os.environ, BLENDER=BLENDER)
    return subprocess.run(
        ["bash", str(ROOT / "scripts" / "blender_run.sh"), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def render_in_blender(tmp_path: Path, setup: str, analyse: str, timeout: float = 300) -> dict:
    """Renders a scene with the CELBOUND engine in Debian's ``blender -b`` (:func:`run_blender`) to a 32-bit
    RGBA EXR: ``setup`` builds the scene (``bpy``, ``np`` and ``scene`` are there), ``analyse`` fills the
    dict ``out`` from ``px``, the EXR's (H, W, 4) float pixels, top row first; ``out`` comes back."""
    script, result, exr = (
        tmp_path / "blender_script.py",
        tmp_path / "blender_result.json",
        tmp_path / "celbound.exr",
    )
    script.write_text(
        f"""
import bpy, json, sys, numpy as np
sys.path.insert(0, {str(HERE)!r})
from blender_scene import set_world_color
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CELBOUND"
scene.render.resolution_percentage = 100
{setup}
scene.render.image_settings.file_format = "OPEN_EXR"; scene.render.image_settings.color_depth = "32"
scene.render.image_settings.color_mode = "RGBA"
scene.render.filepath = r"{exr}"
bpy.ops.render.render(write_still=True)
im = bpy.data.images.load(scene.render.filepath)
px = np.array(im.pixels[:], dtype=np.float64).reshape(im.size[1], im.size[0], 4)[::-1]
out = {{}}
{analyse}
json.dump(out, open(r"{result}", "w"))
"""
    )
    proc = run_blender(["--python", str(script)], timeout=timeout)
    assert result.exists(), proc.stdout + proc.stderr
    return json.loads(result.read_text())
