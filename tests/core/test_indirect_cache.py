"""The irradiance cache (indirect="cache", issue #11): exact pruning stays bit-identical to off, the cache is
deterministic across threads and processes, camera-only changes reuse it and keep every point's indirect
value bit for bit, and banding it adds no speckle."""

from __future__ import annotations

import hashlib
import subprocess
import sys

import numpy as np
import pytest

import celbound
from celbound.bench import scenes as bench_scenes
from celbound.bench.metrics import band_islands as _islands

from .test_pruning import assert_identical, random_scene, render


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("hierarchy,order", [("bvh", "depth_first"), ("octree", "best_first")])
def test_exact_equals_off_with_the_cache(seed, hierarchy, order):
    scene = random_scene(2000 + seed)
    kw = dict(width=64, height=48, bands=3, indirect="cache", indirect_resolution=6, indirect_rays=32)
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", hierarchy=hierarchy, prune_order=order, **kw)
    assert_identical(off, exact)
    assert exact.stats["rays_bounce"] == 0 and exact.stats["indirect_probes"] > 0


def test_node_bounds_spare_look_ups_and_keep_the_bits_across_frames_and_edits():
    """A pixel that shades tries its leaf's bounds on the cached indirect term before it looks the cache up
    (indirect_lookups_saved): exact stays off's bit for bit on a first frame, on a later one that reuses the
    node results (a camera move), and after a light edit that rebuilds the cache."""
    bs = bench_scenes.build("pan", quick=True)
    kw = dict(width=160, height=90, bands=3)
    saved = 0
    for step in range(3):
        if step == 2:
            bs.scene.add_light("point", position=(1.0, -2.0, 3.0), energy=300.0)
        bs.set_frame(2 + step)
        off = render(bs.scene, pruning="off", **kw)
        exact = render(bs.scene, pruning="exact", **kw)
        assert_identical(off, exact)
        assert off.stats["indirect_reused"] == (step == 1) and exact.stats["indirect_reused"]
        saved += exact.stats["indirect_lookups_saved"]
    assert saved > 0


def _hash(result: celbound.RenderResult) -> str:
    h = hashlib.sha256(result.image.tobytes())
    for name in ("band", "depth", "normal"):
        h.update(result.passes[name].tobytes())
    return h.hexdigest()


_PROCESS_SCRIPT = """
import hashlib, celbound
from celbound.bench import scenes
bs = scenes.build("pan", quick=True); bs.set_frame(3)
r = celbound.render(bs.scene, celbound.RenderSettings(width=96, height=54, threads={threads}))
h = hashlib.sha256(r.image.tobytes())
for name in ("band", "depth", "normal"):
    h.update(r.passes[name].tobytes())
print(h.hexdigest())
"""


def test_same_bits_across_threads_and_processes():
    bs = bench_scenes.build("pan", quick=True)
    bs.set_frame(3)
    here = _hash(render(bs.scene, width=96, height=54, threads=2))
    for threads in (1, 3):
        out = subprocess.run(
            [sys.executable, "-c", _PROCESS_SCRIPT.format(threads=threads)],
            capture_output=True,
            text=True,
            check=True,
        )
        assert out.stdout.strip() == here, f"threads={threads} in a fresh process"


def test_camera_moves_reuse_the_cache_and_keep_each_points_value():
    bs = bench_scenes.build("pan", quick=True)
    bs.set_frame(0)
    first = render(bs.scene, width=96, height=54)
    assert not first.stats["indirect_reused"] and first.stats["time_indirect"] > 0
    rng = np.random.default_rng(4)
    points = rng.uniform(-6, 6, size=(500, 3)).astype(np.float32)
    normals = rng.normal(size=(500, 3)).astype(np.float32)
    before = bs.scene.indirect_light(points, normals)
    assert np.all(before >= 0) and before.max() > 0
    bs.set_frame(1)
    second = render(bs.scene, width=96, height=54)
    assert second.stats["indirect_reused"] and second.stats["time_indirect"] == 0.0
    assert second.stats["indirect_rays"] == 0
    np.testing.assert_array_equal(bs.scene.indirect_light(points, normals), before)
    # A light change rebuilds it.
    bs.scene.add_light("point", position=(0.0, 0.0, 3.0), energy=50.0)
    assert not render(bs.scene, width=96, height=54).stats["indirect_reused"]


def test_cached_bounce_adds_far_less_speckle_than_the_path_estimate():
    bs = bench_scenes.build("pan")
    bs.set_frame(0)
    kw = dict(width=480, height=270)
    none = _islands(render(bs.scene, bounces=0, **kw))
    path = _islands(render(bs.scene, indirect="path", **kw))
    cache = _islands(render(bs.scene, indirect="cache", **kw))
    # The path estimate's 8 samples speckle every band edge; the cache's field is smooth, so what islands
    # remain come from geometry and shadows, as without a bounce (a few more where the bounce moves an edge).
    assert path > none + 60, (none, path)
    assert cache - none < 0.1 * (path - none), (none, path, cache)


def test_irradiance_volumes_set_the_grid_and_are_validated():
    bs = bench_scenes.build("pan", quick=True)
    bs.set_frame(0)
    auto = render(bs.scene, width=64, height=36).stats
    bs.scene.add_irradiance_volume((-3.0, -3.0, 0.0), (3.0, 3.0, 2.0), (6, 6, 3))
    placed = render(bs.scene, width=64, height=36).stats
    assert placed["indirect_grids"] >= 2 and placed["indirect_probes"] != auto["indirect_probes"]
    with pytest.raises(ValueError, match="irradiance volume"):
        bs.scene.add_irradiance_volume((0.0, 0.0, 0.0), (0.0, 1.0, 1.0), (4, 4, 4))
    with pytest.raises(ValueError, match="irradiance volume"):  # finite corners, a size past float's range
        bs.scene.add_irradiance_volume((-2e38, -2e38, -2e38), (2e38, 2e38, 2e38), (4, 4, 4))
    with pytest.raises(ValueError, match="indirect_resolution"):
        render(bs.scene, width=8, height=8, indirect_resolution=1)


def _cube_on_a_floor(energy: float) -> celbound.Scene:
    """A 1 m white cube on a 20 m floor under a sun (the scene found by building it in Blender)."""
    from celbound import primitives as prim

    s = celbound.Scene()
    floor, white = s.add_material(base_color=(0.8, 0.8, 0.8)), s.add_material(base_color=(0.9, 0.9, 0.9))
    p, t, _ = prim.plane(20.0)
    s.add_instance(s.add_mesh(p, t), materials=[floor])
    p, t, _ = prim.box((1, 1, 1))
    s.add_instance(s.add_mesh(p, t), transform=prim.transform((0, 2, 0.5)), materials=[white])
    a, b = np.radians(40), np.radians(30)
    s.add_light("sun", direction=(np.sin(b) * np.sin(a), -np.cos(b) * np.sin(a), -np.cos(a)), energy=energy)
    s.set_world(color=(0.3, 0.35, 0.45), strength=0.05)
    s.set_camera(np.array(prim.look_at(np.array([0.0, -9.0, 7.0]), (0, 0, 0), up=(0, 0, 1))), lens=50.0)
    return s


def test_a_small_objects_bounce_on_a_floor_near_a_band_edge_is_one_smooth_region():
    # The floor's lighting sits 0.0012 under a band edge, so the cube's faint bounce lifts a region of it one
    # band. With one direction set for every probe the cache drew that region as streaks along its rays,
    # metres across the floor (IoU 0.53 with the converged path estimate, its farthest pixels 25% beyond the
    # reference's); with probes turned apart and filtered among those that see each other it is one region
    # around the cube, close to the reference's (IoU 0.63 at this size, the reference's own noise included).
    kw = dict(width=160, height=120, bands=4, outline=False)
    lighting = lambda s: render(s, bounces=0, lighting_pass=True, **kw).passes["lighting"][100, 10]  # noqa: E731
    ambient, lit = lighting(_cube_on_a_floor(0.0)), lighting(_cube_on_a_floor(3.0))
    scene = _cube_on_a_floor(3.0 * (0.7488 - ambient) / (lit - ambient))
    assert 0.7486 < lighting(scene) < 0.749
    none = render(scene, bounces=0, **kw)
    floor = none.passes["object"] == 0
    cube = np.argwhere(none.passes["object"] == 1).mean(axis=0)

    def lifted(result):
        mask = floor & (result.passes["band"] > none.passes["band"])
        yy, xx = np.nonzero(mask)
        return mask, np.percentile(np.hypot(yy - cube[0], xx - cube[1]), 99)

    cache, cache_reach = lifted(render(scene, **kw))
    reference, reference_reach = lifted(render(scene, indirect="path", bounce_samples=1024, **kw))
    iou = (cache & reference).sum() / (cache | reference).sum()
    assert iou >= 0.58 and cache_reach <= 1.1 * reference_reach, (iou, cache_reach, reference_reach)
