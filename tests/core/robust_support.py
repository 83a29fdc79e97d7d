"""Helpers of the robustness tests (issue #7): child processes, an animated scene, result comparison, RSS.

Child processes import this module as ``core.robust_support`` with ``tests/`` on ``sys.path`` -- the name
pytest gives it too (tests/ has no __init__.py, tests/core has one).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import celbound
import numpy as np

from .scenes import add_object, box, look_at, plane, uv_sphere

TESTS_DIR = Path(__file__).resolve().parents[1]
REPO = TESTS_DIR.parent

PASS_NAMES = ("depth", "normal", "band", "outline", "object", "prune")
# Statistics that must not change between renders of the same pixels (timings, reuse counts and, with
# image-space culling of whole tiles, rays_primary may: it depends on the tile size).
DETERMINISTIC_STATS = (
    "rays_shadow",
    "rays_bounce",
    "shading_invocations",
    "pixels_shaded",
    "pixels_pruned",
    "triangles_degenerate",
    "tau",
)


# ---------------------------------------------------------------------------------------------- children


def run_child(code: str, timeout: float = 120.0, env: dict | None = None) -> subprocess.CompletedProcess:
    """Runs Python code in a fresh interpreter that can import celbound and ``core.*`` test helpers."""
    prelude = f"import sys; sys.path.insert(0, {str(TESTS_DIR)!r})\n"
    child_env = dict(os.environ)
    child_env.pop("PYTHONSTARTUP", None)
    if env:
        child_env.update(env)
    return subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
        env=child_env,
    )


def describe_exit(proc: subprocess.CompletedProcess) -> str:
    rc = proc.returncode
    how = f"killed by signal {-rc}" if rc < 0 else f"exit code {rc}"
    return f"child {how}\n--- stdout ---\n{proc.stdout[-3000:]}\n--- stderr ---\n{proc.stderr[-5000:]}"


# ---------------------------------------------------------------------------------------------- scenes


def busy_scene() -> celbound.Scene:
    """Something of everything: smooth sphere, flat box, floor, two materials, sun, point and spot light."""
    scene = celbound.Scene()
    scene.set_world(color=(0.1, 0.15, 0.2), strength=1.0)
    red = scene.add_material(base_color=(0.9, 0.2, 0.1), bands=3)
    blue = scene.add_material(base_color=(0.2, 0.3, 0.9), thresholds=[0.2, 0.6, 1.2])
    pp, pt, pn, _ = plane(4.0)
    add_object(scene, pp, pt, normals=pn, object_id=1)
    sp, st, sn = uv_sphere(1.0, center=(0.4, -0.3, 1.1), n_lon=32, n_lat=16)
    add_object(scene, sp, st, normals=sn, materials=[red], material_indices=np.zeros(len(st), np.int32))
    bp, bt = box(center=(-1.4, 0.9, 0.6), half=(0.5, 0.7, 0.6))
    add_object(scene, bp, bt, materials=[blue], material_indices=np.zeros(len(bt), np.int32), object_id=5)
    scene.add_light("sun", direction=(-0.4, 0.3, -1.0), energy=3.0)
    scene.add_light("point", position=(-1.5, 1.5, 2.5), energy=300.0, radius=0.2)
    scene.add_light("spot", position=(2.0, -2.0, 3.0), direction=(-0.5, 0.5, -1.0), energy=800.0)
    scene.set_camera(transform=look_at((5.0, -6.0, 4.0), (0.0, 0.0, 0.5)), type="perspective", lens=35.0)
    return scene


def busy_settings(width=96, height=72, **overrides) -> celbound.RenderSettings:
    kwargs = dict(
        width=width,
        height=height,
        bands=3,
        shadows=True,
        bounces=1,
        bounce_samples=4,
        outline=True,
        seed=3,
        pruning="exact",
    )
    kwargs.update(overrides)
    return celbound.RenderSettings(**kwargs)


FRAMES = range(1, 11)


def animated_camera(frame: int) -> np.ndarray:
    """Frame f of a camera that circles the scene and rises, always looking at its centre."""
    angle = 2.0 * math.pi * (frame - 1) / 24.0
    eye = (7.0 * math.cos(angle), -7.0 * math.sin(angle) - 1.0, 3.0 + 0.2 * frame)
    return look_at(eye, (0.0, 0.0, 0.5))


def render_frames(frames, out_path: str, **settings) -> None:
    """Renders frames of the animated scene in this process, one Scene kept across frames (as a render
    farm job would: the camera moves, everything else stays) and saves them to an .npz file."""
    scene = busy_scene()
    s = busy_settings(80, 60, **settings)
    arrays = {}
    for f in frames:
        scene.set_camera(transform=animated_camera(f), type="perspective", lens=35.0)
        res = celbound.render(scene, s)
        arrays[f"{f}/image"] = res.image
        for name in PASS_NAMES:
            if name in res.passes:
                arrays[f"{f}/{name}"] = res.passes[name]
    np.savez(out_path, **arrays)


# ---------------------------------------------------------------------------------------------- checks


def result_arrays(res) -> dict:
    out = {"image": res.image}
    out.update({k: v for k, v in res.passes.items()})
    return out


def assert_identical(a, b, what: str = "") -> None:
    """Bit-identical image and passes (NaN-aware: same bits), and the same deterministic statistics."""
    aa, bb = result_arrays(a), result_arrays(b)
    assert aa.keys() == bb.keys(), f"{what}: passes differ: {sorted(aa)} vs {sorted(bb)}"
    for k in aa:
        x, y = np.ascontiguousarray(aa[k]), np.ascontiguousarray(bb[k])
        assert x.shape == y.shape and x.dtype == y.dtype, f"{what}: {k} has another shape or dtype"
        if x.tobytes() != y.tobytes():
            diff = np.argwhere(
                x.view(np.uint8).reshape(x.shape[0], -1) != y.view(np.uint8).reshape(y.shape[0], -1)
            )
            raise AssertionError(f"{what}: {k} differs ({len(diff)} bytes; first at row {diff[0][0]})")
    for k in DETERMINISTIC_STATS:
        if k in a.stats or k in b.stats:
            assert a.stats.get(k) == b.stats.get(k), (
                f"{what}: stats[{k!r}] {a.stats.get(k)} != {b.stats.get(k)}"
            )


def rss_bytes() -> int:
    """The resident set size of this process now (Linux)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
