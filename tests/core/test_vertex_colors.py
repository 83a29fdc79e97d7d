"""Vertex colours (docs/guide.md, "Vertex colours"): add_mesh's optional per-vertex `colors` (the add-on's
vertices are face corners), interpolated at the hit, multiply the band colour and the texture, and the albedo
that bounce rays and the irradiance cache read; pruning `exact` stays bit-identical to `off`."""

from __future__ import annotations

import numpy as np
import pytest

import celbound
from celbound import primitives as prim

from .scenes import add_object, plane, uv_sphere
from .test_pruning import assert_identical, render


def coloured_plane(colors, texture=None):
    scene = celbound.Scene()
    positions, triangles, normals, uvs = plane(4.0)
    mat = scene.add_material(base_color=(1.0, 1.0, 1.0), shade_color=(0.5, 0.5, 0.5), texture=texture)
    cols = None if colors is None else np.asarray(colors(positions), dtype=np.float32)
    add_object(scene, positions, triangles, materials=[mat], normals=normals, uvs=uvs, colors=cols)
    scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=3.0)
    scene.set_world(color=(1.0, 1.0, 1.0), strength=0.1)
    scene.set_camera(prim.look_at(np.array([0.0, 0.0, 8.0]), (0, 0, 0), up=(0, 1, 0)), lens=35.0)
    return scene


def left_red_right_green(p):
    return np.where(p[:, :1] < 0, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])


def test_vertex_colours_multiply_the_band_colour():
    plain = render(coloured_plane(None), width=64, height=64, bands=2, bounces=0, outline=False)
    result = render(
        coloured_plane(left_red_right_green), width=64, height=64, bands=2, bounces=0, outline=False
    )
    base = plain.image[32, 32, :3]
    # Vertices at x = ±4 only: the colour is interpolated linearly across the plane.
    left, right, mid = result.image[32, 4, :3], result.image[32, 59, :3], result.image[32, 32, :3]
    assert left[0] > 0.6 * base[0] and left[1] < 0.25 * base[1] and left[2] == 0.0
    assert right[1] > 0.6 * base[1] and right[0] < 0.25 * base[0]
    np.testing.assert_allclose(mid[:2], 0.5 * base[:2], rtol=0.08)


def test_vertex_colours_multiply_the_texture():
    texture = np.zeros((2, 2, 4), dtype=np.float32)
    texture[...] = (0.5, 1.0, 1.0, 1.0)
    result = render(
        coloured_plane(lambda p: np.full((len(p), 3), (1.0, 0.5, 1.0)), texture),
        width=32,
        height=32,
        bands=2,
        bounces=0,
        outline=False,
    )
    plain = render(coloured_plane(None), width=32, height=32, bands=2, bounces=0, outline=False)
    np.testing.assert_allclose(result.image[16, 16, :3], plain.image[16, 16, :3] * (0.5, 0.5, 1.0), rtol=1e-5)


def test_colours_are_validated_and_clamped():
    scene = celbound.Scene()
    positions, triangles, _, _ = plane(1.0)
    with pytest.raises(ValueError, match="colors"):
        scene.add_mesh(positions, triangles, colors=np.ones((len(positions) - 1, 3)))
    bad = np.ones((len(positions), 3))
    bad[0, 1] = np.nan
    with pytest.raises(ValueError, match="colors"):
        scene.add_mesh(positions, triangles, colors=bad)
    scene.add_mesh(positions, triangles, colors=np.full((len(positions), 3), 7.0))  # clamped to 1


def bounce_scene(wall_color):
    """A white floor lit by a sun that only a wall, coloured by vertex colours, reflects onto it."""
    scene = celbound.Scene()
    positions, triangles, normals, _ = plane(6.0)
    add_object(scene, positions, triangles, normals=normals)
    wall = np.array([[2, -6, 0], [2, 6, 0], [2, 6, 6], [2, -6, 6]], dtype=np.float32)
    add_object(
        scene,
        wall,
        np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32),
        colors=np.full((4, 3), wall_color, dtype=np.float32),
    )
    sphere_p, sphere_t, sphere_n = uv_sphere(0.8, center=(-1.0, 0.0, 0.8), n_lon=32, n_lat=16)
    add_object(scene, sphere_p, sphere_t, normals=sphere_n)
    scene.add_light("sun", direction=(1.0, 0.0, -0.3), energy=4.0)
    scene.set_world(color=(1.0, 1.0, 1.0), strength=0.05)
    scene.set_camera(prim.look_at(np.array([-6.0, -8.0, 6.0]), (0, 0, 0.5)), lens=35.0)
    return scene


@pytest.mark.parametrize("indirect", ["path", "cache"])
def test_albedo_takes_the_vertex_colour_in_bounces(indirect):
    kw = dict(
        width=64, height=48, bands=3, bounces=1, bounce_samples=8, indirect=indirect, lighting_pass=True
    )
    white = render(bounce_scene((1.0, 1.0, 1.0)), **kw)
    black = render(bounce_scene((0.0, 0.0, 0.0)), **kw)
    floor = white.passes["object"] == 0
    assert floor.sum() > 200
    lw, lb = white.passes["lighting"][floor], black.passes["lighting"][floor]
    ok = np.isfinite(lw) & np.isfinite(lb)
    assert np.mean(lw[ok]) > np.mean(lb[ok]) + 1e-3, "a black wall reflects nothing"


def test_exact_equals_off_with_vertex_colours():
    rng = np.random.default_rng(3)
    scene = bounce_scene((0.3, 0.9, 0.6))
    positions, triangles, normals = uv_sphere(0.7, center=(1.0, -2.0, 0.7), n_lon=32, n_lat=16)
    add_object(scene, positions, triangles, normals=normals, colors=rng.random((len(positions), 3)))
    for kw in (
        dict(bands=2, bounces=0),
        dict(bands=3, bounces=1, bounce_samples=8, indirect="path"),
        dict(bands=3, bounces=1, indirect="cache"),
    ):
        off = render(scene, width=80, height=60, pruning="off", **kw)
        exact = render(scene, width=80, height=60, pruning="exact", **kw)
        assert_identical(off, exact)
