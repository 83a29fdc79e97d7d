"""The viewport's texture upload in a real Blender 3.4 window (Debian's binary under Xvfb): the bpy wheel
and ``blender -b`` refuse every ``gpu.types.Buffer`` ("not available in background mode")."""

from __future__ import annotations

import json
import shutil

import pytest

from .conftest import needs_blender

pytestmark = [
    needs_blender,
    pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="no xvfb-run (apt-get install xvfb)"),
]

UPLOAD = """
import json, time
import bpy, gpu, numpy as np
from celbound_blender import compat
img = np.random.default_rng(1).random((900, 1600, 4), dtype=np.float32)
out = {}
best = 1e9
for _ in range(3):
    t0 = time.perf_counter(); buf = compat.gpu_float_buffer(img); best = min(best, time.perf_counter() - t0)
out["path"], out["fast"] = compat.GPU_BUFFER_PATH, best
t0 = time.perf_counter(); gpu.types.Buffer("FLOAT", img.size, img.ravel().tolist())
out["list"] = time.perf_counter() - t0
flat = img.ravel()
out["same"] = bool(np.allclose(buf[:8], flat[:8]) and np.allclose(buf[-8:], flat[-8:]) and len(buf) == flat.size)
tex = gpu.types.GPUTexture((1600, 900), format="RGBA16F", data=buf)
out["texture"] = list(tex.read().dimensions) if hasattr(tex, "read") else None
# The viewport's draw path: the region-sized texture and the cached unit quad (viewport._draw_frame).
t0 = time.perf_counter()
tex2 = compat.upload_texture(tex, img)
out["upload_texture"] = time.perf_counter() - t0
out["texture_size"] = [tex2.width, tex2.height]
shader, batch = compat.image_quad()
out["quad"] = [type(shader).__name__, type(batch).__name__]
open(r"{path}", "w").write(json.dumps(out))
# quit_blender only works from the event loop, not while the start-up runs this script
bpy.app.timers.register(lambda: bpy.ops.wm.quit_blender() and None, first_interval=0.1)
"""


def test_texture_upload_uses_the_array_buffer_not_a_list(tmp_path, monkeypatch):
    result = tmp_path / "upload.json"
    script = tmp_path / "upload.py"
    script.write_text(UPLOAD.replace("{path}", str(result)))
    monkeypatch.setenv("CELBOUND_WINDOW", "1")
    import os
    import subprocess

    from .conftest import ROOT

    proc = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 640x480x24", "bash", str(ROOT / "scripts" / "blender_run.sh"),
         "--python", str(script)],
        cwd=ROOT, env=dict(os.environ), capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert result.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    out = json.loads(result.read_text())
    print(
        f"upload 1600x900 in Blender 3.4: {out['path']} {out['fast'] * 1000:.2f} ms, list "
        f"{out['list'] * 1000:.0f} ms, GPUTexture {out['upload_texture'] * 1000:.1f} ms"
    )
    assert out["same"] and out["path"] in ("array", "protocol")
    assert out["fast"] < out["list"] / 10
    assert out["texture_size"] == [1600, 900] and out["quad"] == ["GPUShader", "GPUBatch"]
