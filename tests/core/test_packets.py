"""Primary visibility by ray packets (the default, ``packets=True``) against one ray at a time
(``packets=False``): the same image, passes and ray counts, bit for bit, on real models and on instanced
scenes, with perspective and orthographic cameras, anti-aliasing, hulls, regions, tile sizes and pruning."""

from __future__ import annotations

import math

import celbound
import numpy as np
import pytest

from .robust_support import assert_identical, busy_scene, busy_settings
from .scenes import look_at, rotate, scale, translate, uv_sphere

PRIMARY_STATS = ("rays_primary", "tiles_culled", "pixels_culled", "rays_antialias", "pixels_antialiased")


def both(scene, settings, what=""):
    """Renders with packets on and off; asserts that nothing differs; returns the packet render."""
    settings.packets = True
    packed = celbound.render(scene, settings)
    settings.packets = False
    single = celbound.render(scene, settings)
    settings.packets = True
    assert_identical(packed, single, what)
    for k in PRIMARY_STATS:
        assert packed.stats[k] == single.stats[k], f"{what}: stats[{k!r}]"
    return packed


def test_packets_are_the_default():
    assert celbound.RenderSettings().packets is True
    assert celbound.RenderSettings(packets=False).packets is False


@pytest.mark.parametrize("name", ["bunny", "spot", "teapot", "cornell"])
def test_models_render_the_same(name):
    from .test_assets import LOADERS, render_model

    model = LOADERS[name]()
    a = render_model(model, name, packets=True, antialias=2)
    b = render_model(model, name, packets=False, antialias=2)
    assert_identical(a, b, name)
    assert a.stats["rays_primary"] == b.stats["rays_primary"]


def instanced_scene():
    """Spheres in many instances: rotated, mirrored, non-uniformly scaled, overlapping, some with hulls."""
    scene = celbound.Scene()
    hull = scene.add_material(base_color=(0.8, 0.5, 0.3), hull=True, hull_width=0.03)
    plain = scene.add_material(base_color=(0.3, 0.6, 0.8), bands=3)
    sp, st, sn = uv_sphere(0.5, n_lon=24, n_lat=12)
    sphere = scene.add_mesh(sp, st, normals=sn)
    rng = np.random.default_rng(3)
    for i in range(60):
        sx, sy, sz = rng.uniform(0.5, 1.5, size=3)
        m = (
            translate(rng.uniform(-3, 3, size=3))
            @ rotate("xyz"[i % 3], float(rng.uniform(0, 2 * math.pi)))
            @ scale((rng.choice([-1.0, 1.0]) * sx, sy, sz))
        )
        scene.add_instance(sphere, transform=m, materials=[hull if i % 4 == 0 else plain])
    # Two instances at one place: every hit there ties.
    scene.add_instance(sphere, transform=translate((0.0, 0.0, 0.0)), materials=[plain])
    scene.add_instance(sphere, transform=translate((0.0, 0.0, 0.0)), materials=[hull])
    scene.add_light("sun", direction=(0.3, 0.5, -1.0), energy=3.0)
    return scene


@pytest.mark.parametrize("camera", ["perspective", "orthographic"])
def test_instanced_scene_renders_the_same(camera):
    scene = instanced_scene()
    eye = look_at((7.0, -6.0, 4.0), (0.0, 0.0, 0.0))
    scene.set_camera(transform=eye, type=camera, lens=35.0, ortho_scale=9.0)
    for tile_size, pruning, aa in [(32, "exact", 0), (7, "off", 2), (64, "paper", 0)]:
        s = busy_settings(120, 80, tile_size=tile_size, pruning=pruning, antialias=aa, bounces=0)
        full = both(scene, s, f"{camera}, tile {tile_size}, {pruning}")
        assert full.stats["rays_primary"] > 0
        s.region = (23, 9, 101, 64)
        region = both(scene, s, f"{camera}, region")
        assert np.array_equal(region.image, full.image[9:64, 23:101])


def set_matrix_camera(scene) -> None:
    """A camera given as view and OpenGL projection matrices (as the add-on passes Blender's)."""
    view = np.linalg.inv(look_at((5.0, -4.0, 3.0), (0.0, 0.0, 0.5)))
    f, n, far = 1.0 / math.tan(0.45), 0.1, 50.0
    proj = np.array(
        [
            [f / 1.4, 0, 0, 0],
            [0, f, 0, 0],
            [0, 0, (far + n) / (n - far), 2 * far * n / (n - far)],
            [0, 0, -1, 0],
        ]
    )
    scene.set_camera_matrices(view, proj)


def test_matrix_camera_and_busy_scene():
    scene = busy_scene()
    set_matrix_camera(scene)
    both(scene, busy_settings(96, 64, antialias=1), "matrices")


def test_culled_tiles_cast_no_primary_rays():
    scene = celbound.Scene()
    sp, st, sn = uv_sphere(0.2, n_lon=16, n_lat=8)
    scene.add_instance(scene.add_mesh(sp, st, normals=sn), transform=translate((-1.5, 0.9, -5.0)))
    scene.set_camera(transform=np.eye(4), lens=50.0)
    r = both(scene, celbound.RenderSettings(width=256, height=160, bounces=0, shadows=False), "culling")
    assert r.stats["tiles_culled"] > r.stats["tiles_total"] / 2
    assert r.stats["rays_primary"] + r.stats["pixels_culled"] == 256 * 160
