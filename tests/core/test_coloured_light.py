"""Coloured light and world colour (tint.hpp, docs/guide.md "Coloured light"): the lit colour takes the
chromaticity of the ambient plus every light's unshadowed term, the shade colour the world's, and the band is
still decided from the scalar lighting, so pruning `exact` stays bit-identical to `off`."""

from __future__ import annotations

import numpy as np

import celbound
from celbound import primitives as prim

from .scenes import add_object, plane, uv_sphere
from .test_pruning import assert_identical, render


def coloured_scene(world=(0.1, 0.2, 0.5)) -> celbound.Scene:
    scene = celbound.Scene()
    positions, triangles, _, _ = plane(8.0)
    add_object(scene, positions, triangles)
    positions, triangles, normals = uv_sphere(1.0, center=(0.0, 0.0, 1.0), n_lon=48, n_lat=24)
    add_object(scene, positions, triangles, normals=normals)
    scene.add_light("sun", direction=(0.4, 0.3, -1.0), energy=3.0, color=(1.0, 0.55, 0.15))
    scene.add_light("point", position=(-3.0, -2.0, 3.0), energy=400.0, color=(0.2, 0.4, 1.0))
    scene.add_light(
        "area",
        position=(2.0, -3.0, 2.5),
        direction=(-0.5, 0.8, -0.6),
        energy=300.0,
        color=(0.3, 1.0, 0.3),
        size=1.5,
        shape="disk",
    )
    scene.set_world(color=world, strength=0.4)
    scene.set_camera(prim.look_at(np.array([0.0, -9.0, 5.0]), (0, 0, 0.5)), lens=35.0)
    return scene


def test_exact_equals_off_with_coloured_lights_and_world():
    scene = coloured_scene()
    pruned = 0
    for kw in (
        dict(bands=2, bounces=0, shadows=False),
        dict(bands=3, bounces=0),
        dict(bands=2, bounces=1, bounce_samples=8),
        dict(quantizer="tau", tau=0.2),
    ):
        off = render(scene, width=96, height=72, pruning="off", **kw)
        exact = render(scene, width=96, height=72, pruning="exact", **kw)
        assert_identical(off, exact)
        pruned += exact.stats["pixels_pruned"]
        rgb = exact.image[..., :3][exact.passes["band"] >= 0]
        spread = rgb.max(axis=-1) - rgb.min(axis=-1)
        assert np.median(spread) > 0.05, "the lights tint the surfaces"
    assert pruned > 500, "pruned pixels take the same tint"


def test_one_coloured_sun_gives_the_lit_band_its_colour_and_the_shade_band_the_worlds():
    scene = celbound.Scene()
    positions, triangles, _, _ = plane(8.0)
    add_object(scene, positions, triangles)
    positions, triangles, normals = uv_sphere(1.0, center=(0.0, 0.0, 1.0), n_lon=48, n_lat=24)
    add_object(scene, positions, triangles, normals=normals)
    sun, world = np.array([1.0, 0.5, 0.2]), np.array([0.2, 0.3, 0.9])
    scene.add_light("sun", direction=(0.5, 0.2, -1.0), energy=4.0, color=tuple(sun))
    scene.set_world(color=tuple(world), strength=0.0)  # no ambient: the lit tint is the sun's exactly
    scene.set_camera(prim.look_at(np.array([0.0, -9.0, 5.0]), (0, 0, 0.5)), lens=35.0)
    result = render(scene, width=96, height=72, bands=2, outline=False)
    band, rgb = result.passes["band"], result.image[..., :3]
    lit, shade = rgb[band == 1], rgb[band == 0]
    assert len(lit) > 100 and len(shade) > 100
    chroma = lambda c: c / (0.2126 * c[..., 0:1] + 0.7152 * c[..., 1:2] + 0.0722 * c[..., 2:3])  # noqa: E731
    np.testing.assert_allclose(chroma(lit), np.broadcast_to(chroma(sun), lit.shape), rtol=1e-5)
    np.testing.assert_allclose(chroma(shade), np.broadcast_to(chroma(world), shade.shape), rtol=1e-5)
