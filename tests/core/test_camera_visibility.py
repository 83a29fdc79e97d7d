"""Instances hidden from the camera (``add_instance(camera_visible=False)``, Blender's Visible To › Camera
off): camera rays (primary, anti-aliasing, blend layers, the rasterizer) pass through them, while they still
cast shadows (unless ``casts_shadows=False``) and bounce light; pruning `exact` stays bit-identical to `off`."""

from __future__ import annotations

import numpy as np
import pytest

import celbound
from celbound import primitives as prim

from .scenes import plane, uv_sphere
from .test_pruning import assert_identical, render


def scene_with_sphere(sphere: bool = True, camera_visible: bool = True, casts_shadows: bool = True):
    scene = celbound.Scene()
    mat = scene.add_material(base_color=(1.0, 1.0, 1.0))
    p, t, n, _ = plane(6.0)
    scene.add_instance(scene.add_mesh(p, t, normals=n), object_id=1, materials=[mat])
    if sphere:
        p, t, n = uv_sphere(1.0, center=(0.0, 0.0, 1.2), n_lon=48, n_lat=24)
        scene.add_instance(
            scene.add_mesh(p, t, normals=n),
            object_id=2,
            materials=[mat],
            camera_visible=camera_visible,
            casts_shadows=casts_shadows,
        )
    scene.add_light("sun", direction=(0.6, 0.2, -1.0), energy=3.0)
    scene.set_world(color=(0.2, 0.3, 0.5), strength=0.3)
    scene.set_camera(prim.look_at(np.array([0.0, -8.0, 4.0]), (0, 0, 0.7)), lens=40.0)
    return scene


KW = dict(width=96, height=72, bands=2, bounces=0)


def test_a_sphere_hidden_from_the_camera_still_casts_its_shadow():
    seen = render(scene_with_sphere(), **KW)
    hidden = render(scene_with_sphere(camera_visible=False), **KW)
    none = render(scene_with_sphere(sphere=False), **KW)
    sphere = seen.passes["object"] == 2
    assert sphere.sum() > 300
    assert not np.any(hidden.passes["object"] == 2), "camera rays pass through it"
    # Its shadow: ground pixels shaded darker than without the sphere, the same as where it is seen.
    ground = (hidden.passes["object"] == 1) & (none.passes["object"] == 1)
    shadow = ground & (hidden.passes["band"] < none.passes["band"])
    assert shadow.sum() > 100
    open_ground = ground & ~sphere & (seen.passes["outline"] == 0) & (hidden.passes["outline"] == 0)
    assert np.array_equal(hidden.passes["band"][open_ground], seen.passes["band"][open_ground])


def test_hidden_and_casting_no_shadow_is_the_scene_without_it():
    """With no bounce, an instance that neither the camera nor a shadow ray sees changes no bit."""
    gone = render(scene_with_sphere(camera_visible=False, casts_shadows=False), **KW)
    none = render(scene_with_sphere(sphere=False), **KW)
    assert_identical(gone, none)


@pytest.mark.parametrize(
    "kw",
    [
        dict(bounces=1),
        dict(bounces=1, indirect="path", bounce_samples=4),
        dict(antialias=4),
        dict(packets=False),
        dict(visibility="raster"),
    ],
    ids=["cache", "path", "antialias", "single-rays", "raster"],
)
def test_exact_equals_off_and_every_camera_ray_skips_it(kw):
    """Every way a camera ray is traced skips the hidden instance; bounce light still sees it."""
    scene = scene_with_sphere(camera_visible=False)
    args = {**KW, **kw}
    off = render(scene, pruning="off", **args)
    exact = render(scene, pruning="exact", **args)
    assert_identical(off, exact)
    assert not np.any(off.passes["object"] == 2)
    reference = render(scene_with_sphere(camera_visible=False), pruning="off", **KW)
    assert np.array_equal(off.passes["object"], reference.passes["object"])
