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
    glow = scene.add_material(
        base_color=(0.0, 0.0, 0.0),
        shade_color=(0.0, 0.0, 0.0),
        emission_color=(0.8, 0.3, 0.1),
        emission_strength=emission_strength,
    )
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
    np.testing.assert_allclose(
        glowing.image[sphere][:, :3], np.broadcast_to((1.6, 0.6, 0.2), (sphere.sum(), 3)), rtol=1e-6
    )
    np.testing.assert_array_equal(
        glowing.image[~sphere], dark.image[~sphere]
    )  # the plane gets no light from it


def test_an_emission_texture_multiplies_the_emission_where_it_is_read_and_exact_equals_off():
    """An emissive map: a 2 x 2 texture (Closest) on a plane seen straight down. Each quarter of the plane
    shows its band colour plus emission_color × strength × its texel's RGB (a black texel: no glow), the
    texture read through texture_transform as the base texture is (here turned so its columns run along
    v), and pruning (exact) gives the same bits as off."""
    texels = np.array([[[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [[0.0, 1.0, 0.5], [1.0, 1.0, 1.0]]], np.float32)
    swap = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # u' = v, v' = u

    def scene(emission_texture, transform=None):
        s = celbound.Scene()
        glow = s.add_material(
            base_color=(0.2, 0.2, 0.2),
            emission_color=(0.5, 0.5, 0.5),
            emission_strength=2.0,
            emission_texture=emission_texture,
            texture_interpolation="closest",
            texture_transform=transform,
        )
        p, t, n, uv = plane(1.0)
        s.add_instance(s.add_mesh(p, t, normals=n, uvs=uv), object_id=1, materials=[glow])
        s.add_light("sun", direction=(0.0, 0.0, -1.0), energy=3.0)
        s.set_camera(prim.look_at(np.array([0.0, 0.0, 5.0]), (0, 0, 0), up=(0, 1, 0)), ortho_scale=2.0)
        return s

    kw = dict(width=64, height=64, bands=2, bounces=0, outline=False)
    plain = render(scene(None), pruning="off", **kw).image[..., :3]
    for transform in (None, swap):
        off = render(scene(texels, transform), pruning="off", **kw)
        exact = render(scene(texels, transform), pruning="exact", **kw)
        np.testing.assert_array_equal(off.image, exact.image)
        glow = off.image[..., :3] - (plain - 1.0)  # the band colour of the plain render is plain - 1 (glow 1)
        for row, v in ((16, 1), (48, 0)):  # image rows from the top: v = 1 first (texture row 0 is v = 1)
            for col, u in ((16, 0), (48, 1)):
                read = texels[1 - v, u] if transform is None else texels[1 - u, v]  # (u, v) read at (v, u)
                np.testing.assert_allclose(glow[row, col], read, atol=1e-6, err_msg=f"{transform} {u} {v}")
