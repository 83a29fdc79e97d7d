"""Emission (docs/guide.md, "Emission"): emission_color × emission_strength is added to the band colour; a
material with a black base and shade colour (the add-on's Emission-shader-only materials) shows exactly its
emission whatever the lighting, and emission lights no other surface."""

from __future__ import annotations

import numpy as np

import celbound
from celbound import primitives as prim

from .scenes import plane, uv_sphere
from .test_pruning import render


def scene_with(emission_strength):
    scene = celbound.Scene()
    white = scene.add_material(base_color=(1.0, 1.0, 1.0))
    glow = scene.add_material(base_color=(0.0, 0.0, 0.0), shade_color=(0.0, 0.0, 0.0),
                              emission_color=(0.8, 0.3, 0.1), emission_strength=emission_strength)
    p, t, n, _ = plane(6.0)
    scene.add_instance(scene.add_mesh(p, t, normals=n), object_id=1, materials=[white])
    p, t, n = uv_sphere(1.0, center=(0.0, 0.0, 1.0), n_lon=48, n_lat=24)
    scene.add_instance(scene.add_mesh(p, t, normals=n), object_id=2, materials=[glow])
    scene.add_light("sun", direction=(0.6, 0.0, -1.0), energy=3.0)
    scene.set_world(color=(0.2, 0.3, 0.5), strength=0.3)
    scene.set_camera(prim.look_at(np.array([0.0, -8.0, 4.0]), (0, 0, 0.7)), lens=40.0)
    return scene


def test_emission_only_material_shows_its_emission_and_lights_nothing():
    kw = dict(width=96, height=72, bands=3, bounces=1, bounce_samples=8, indirect="path", outline=False)
    glowing, dark = render(scene_with(2.0), **kw), render(scene_with(0.0), **kw)
    sphere = glowing.passes["object"] == 2
    assert sphere.sum() > 500
    np.testing.assert_allclose(glowing.image[sphere][:, :3], np.broadcast_to((1.6, 0.6, 0.2), (sphere.sum(), 3)),
                               rtol=1e-6)
    np.testing.assert_array_equal(glowing.image[~sphere], dark.image[~sphere])  # the plane gets no light from it
