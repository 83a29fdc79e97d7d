"""Primary visibility by rasterization (``visibility="raster"``) against traced rays (``"rays"``, the
default): the same image, passes and deterministic statistics, bit for bit, on the shared models, on
instanced scenes (mirrored, overlapping, hulls, exact ties) with perspective, orthographic and matrix cameras,
regions and tile sizes, and on the three bench scenes; and few pixels left to traced rays."""

from __future__ import annotations


import celbound
import numpy as np
import pytest

from .robust_support import assert_identical, busy_scene, busy_settings
from .scenes import look_at
from .test_packets import instanced_scene, set_matrix_camera


def both(scene, settings, what="", max_fallback=0.15):
    """Renders with visibility rays and raster; asserts that nothing differs; returns the raster render."""
    settings.visibility = "rays"
    rays = celbound.render(scene, settings)
    settings.visibility = "raster"
    raster = celbound.render(scene, settings)
    settings.visibility = "rays"
    assert_identical(rays, raster, what)
    assert raster.stats["rays_primary"] == rays.stats["rays_primary"], what
    assert rays.stats["pixels_raster_fallback"] == 0
    if raster.stats["rays_primary"] > 0:
        assert raster.stats["raster_triangles"] > 0, what
        assert raster.stats["pixels_raster_fallback"] <= max_fallback * raster.stats["rays_primary"], what
    return raster


def test_setting_round_trips():
    assert celbound.RenderSettings().visibility == "rays"
    assert celbound.RenderSettings(visibility="raster").visibility == "raster"
    with pytest.raises(Exception):
        celbound.RenderSettings(visibility="cones")


@pytest.mark.parametrize("name", ["bunny", "spot", "teapot", "cornell"])
def test_models_render_the_same(name):
    from .test_assets import LOADERS, render_model

    model = LOADERS[name]()
    a = render_model(model, name, visibility="rays", antialias=2)
    b = render_model(model, name, visibility="raster", antialias=2)
    assert_identical(a, b, name)
    assert b.stats["pixels_raster_fallback"] < 0.1 * b.stats["rays_primary"]


@pytest.mark.parametrize("camera", ["perspective", "orthographic"])
def test_instanced_scene_renders_the_same(camera):
    scene = instanced_scene()
    eye = look_at((7.0, -6.0, 4.0), (0.0, 0.0, 0.0))
    scene.set_camera(transform=eye, type=camera, lens=35.0, ortho_scale=9.0, shift_x=0.1)
    for tile_size, pruning, aa, threads in [(32, "exact", 0, 2), (7, "off", 2, 1), (64, "paper", 0, 2)]:
        s = busy_settings(
            120, 80, tile_size=tile_size, pruning=pruning, antialias=aa, bounces=0, threads=threads
        )
        # Two coincident instances tie on every pixel they cover: those pixels are traced.
        full = both(scene, s, f"{camera}, tile {tile_size}, {pruning}", max_fallback=0.4)
        s.region = (23, 9, 101, 64)
        region = both(scene, s, f"{camera}, region", max_fallback=0.4)
        assert np.array_equal(region.image, full.image[9:64, 23:101])


def test_matrix_camera_and_busy_scene():
    scene = busy_scene()
    set_matrix_camera(scene)
    both(scene, busy_settings(96, 64, antialias=1), "matrices", max_fallback=0.3)


@pytest.mark.parametrize("name", ["pan", "layered", "crowd"])
def test_bench_scenes_render_the_same(name):
    from celbound.bench import scenes

    bs = scenes.build(name, quick=True)
    for pruning, shadows, outline in [("off", False, False), ("exact", True, True)]:
        s = celbound.RenderSettings(
            width=320, height=180, pruning=pruning, shadows=shadows, bounces=0, outline=outline, threads=2
        )
        r = both(bs.scene, s, f"{name}, {pruning}")
        assert r.stats["pixels_raster_fallback"] < 0.1 * r.stats["rays_primary"]
