"""Resources inside Blender (issue #7): a Blender process that renders 100 frames in a row with Celbound
does not grow."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy
from .test_bpy_engine import TEST_SCENE

pytestmark = needs_bpy


def test_rss_grows_under_5_percent_over_100_renders(tmp_path):
    out = run_bpy(
        TEST_SCENE
        + """
import resource
def rss_mib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
scene.render.engine = "CELBOUND"
scene.render.filepath = str(__import__("pathlib").Path.cwd() / "frame.png")
for _ in range(10):  # warm-up: caches, allocator pools and the first exports settle
    bpy.ops.render.render()
before = rss_mib()
for k in range(100):
    scene.frame_set(1 + k % 3)  # frames: the kept core scene is checked and reused each time
    bpy.ops.render.render()
out["before"], out["after"] = before, rss_mib()
""",
        tmp_path,
        timeout=600,
    )
    growth = (out["after"] - out["before"]) / out["before"]
    print(f"RSS {out['before']:.1f} -> {out['after']:.1f} MiB ({100 * growth:+.2f}%)")
    assert growth < 0.05, out
