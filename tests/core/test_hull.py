"""Inverted-hull outlines (docs/python-api.md, "Inverted hull"): a shell around a material's triangles,
pushed out along smoothed normals, seen only from inside by primary rays, in the material's hull colour."""

from __future__ import annotations

import math

import celbound
import numpy as np
import pytest
from celbound import primitives as prim

from .scenes import box, uv_sphere

BLUE = (0.0, 0.0, 1.0)


def split_cube(half=1.0):
    """A cube with hard edges as exporters write it: 24 vertices (4 per face, split along every edge) with
    flat per-face normals."""
    p, t = box(half=half)
    positions, triangles, normals = [], [], []
    for tri in t:
        a, b, c = p[tri]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        base = len(positions)
        positions += [a, b, c]
        normals += [n, n, n]
        triangles.append((base, base + 1, base + 2))
    return np.array(positions), np.array(triangles), np.array(normals)


def cube_scene(hull=True, width=0.06, pixels=False, transparent=True):
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=0.5, transparent=transparent)
    mat = scene.add_material(
        base_color=(0.8, 0.6, 0.4), hull=hull, hull_width=width, hull_width_pixels=pixels, hull_color=BLUE
    )
    p, t, n = split_cube()
    mesh = scene.add_mesh(p, t, normals=n)
    scene.add_instance(mesh, transform=prim.transform((0, 0, 0), (1.0, 1.0, 1.0), 0.6), materials=[mat])
    scene.add_light("sun", direction=(0.3, 0.5, -1.0), energy=3.0)
    scene.set_camera(prim.look_at((4.0, -5.0, 3.5), (0.0, 0.0, 0.0)), lens=45.0)
    return scene


def settings(W=160, H=120, **kw):
    return celbound.RenderSettings(**(dict(width=W, height=H, outline=False, bounce_samples=4) | kw))


def is_blue(res):
    return np.all(res.image[..., :3] == np.asarray(BLUE, np.float32), axis=-1)


def ring_outside(obj):
    """Background pixels with an object pixel among their 4 neighbours."""
    hit = obj >= 0
    near = np.zeros_like(hit)
    near[1:] |= hit[:-1]
    near[:-1] |= hit[1:]
    near[:, 1:] |= hit[:, :-1]
    near[:, :-1] |= hit[:, 1:]
    return near & ~hit


def test_hull_closes_around_a_cube_with_hard_edges():
    res = celbound.render(cube_scene(), settings())
    ring = ring_outside(res.passes["object"])
    assert ring.sum() > 200
    blue = is_blue(res)
    # Every background pixel touching the cube is covered by its hull: no gap at edges or corners.
    assert blue[ring].all(), f"{int((~blue[ring]).sum())} gaps"
    np.testing.assert_array_equal(res.passes["outline"] == 1.0, blue)
    # Without welding by position the split vertices would move apart: the hull covers only what the cube's
    # silhouette grows by, never the cube's own front faces.
    plain = celbound.render(cube_scene(hull=False), settings())
    inside = plain.passes["object"] >= 0
    assert not blue[inside & ~shift_ring(inside, 3)].any()


def shift_ring(mask, k):
    """Pixels within k steps (4-neighbourhood) of ~mask."""
    out = ~mask
    for _ in range(k):
        grown = out.copy()
        grown[1:] |= out[:-1]
        grown[:-1] |= out[1:]
        grown[:, 1:] |= out[:, :-1]
        grown[:, :-1] |= out[:, 1:]
        out = grown
    return out


def test_hull_changes_nothing_but_its_own_pixels():
    """Invisible to shadow and bounce rays: every pixel the hull does not cover is the hull-less render's."""
    with_hull = celbound.render(cube_scene(transparent=False), settings())
    without = celbound.render(cube_scene(hull=False, transparent=False), settings())
    free = ~is_blue(with_hull)
    np.testing.assert_array_equal(with_hull.image[free], without.image[free])
    for name in ("band", "object", "depth"):
        np.testing.assert_array_equal(with_hull.passes[name], without.passes[name])
    assert with_hull.stats["rays_shadow"] == without.stats["rays_shadow"]
    assert with_hull.stats["hull_triangles"] == 12 and without.stats["hull_triangles"] == 0
    off = celbound.render(cube_scene(), settings(hull=False))
    assert not is_blue(off).any()


def two_spheres(pixels):
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=0.5, transparent=True)
    mat = scene.add_material(
        hull=True, hull_width=4.0 if pixels else 0.08, hull_width_pixels=pixels, hull_color=BLUE
    )
    sp, st, sn = uv_sphere(1.0, n_lon=96, n_lat=48)
    mesh = scene.add_mesh(sp, st, normals=sn)
    scene.add_instance(mesh, transform=prim.transform((-1.6, 0.0, 0.0)), object_id=0, materials=[mat])
    scene.add_instance(mesh, transform=prim.transform((1.6, 12.0, 0.0)), object_id=1, materials=[mat])
    scene.set_camera(prim.look_at((0.0, -8.0, 0.0), (0.0, 0.0, 0.0)), lens=35.0)
    return scene


def side_thickness(res, object_id):
    obj = res.passes["object"]
    blue = is_blue(res)
    y = int(np.median(np.nonzero(obj == object_id)[0]))
    x = int(np.nonzero(obj[y] == object_id)[0].min()) - 1
    n = 0
    while x >= 0 and blue[y, x]:
        n += 1
        x -= 1
    return n


@pytest.mark.parametrize("pixels", [False, True])
def test_hull_width_in_world_units_or_on_screen(pixels):
    res = celbound.render(two_spheres(pixels), settings(320, 200))
    near, far = side_thickness(res, 0), side_thickness(res, 1)
    if pixels:  # constant on screen: 4 px at either distance
        assert abs(near - 4) <= 1 and abs(far - 4) <= 1, (near, far)
    else:  # world units: the far sphere (2.4x the distance) gets a thinner band
        assert near >= 2 * far >= 2, (near, far)


def test_hull_pixels_follow_the_reference_height():
    s = two_spheres(True)
    small = celbound.render(s, settings(320, 200, outline_reference_height=200))
    large = celbound.render(s, settings(640, 400, outline_reference_height=200))
    assert abs(side_thickness(small, 0) - 4) <= 1
    assert abs(side_thickness(large, 0) - 8) <= 1


def test_tile_culling_keeps_hull_pixels_beyond_the_geometry():
    s = cube_scene(width=0.3)
    a = celbound.render(s, settings(tile_size=4))
    b = celbound.render(s, settings(tile_size=64))
    np.testing.assert_array_equal(a.image, b.image)
    assert is_blue(a).sum() > 0


def test_hull_and_edge_lines_at_once():
    res = celbound.render(cube_scene(), settings(outline=True, outline_color=(1.0, 0.0, 0.0)))
    red = np.all(res.image[..., :3] == np.array([1, 0, 0], np.float32), axis=-1)
    assert red.any() and is_blue(res).any()


def test_bad_hull_values_are_refused():
    for kwargs in ({"hull_width": -1.0}, {"hull_width": math.nan}, {"hull_color": (1, -1, 0)}):
        with pytest.raises(ValueError, match=next(iter(kwargs))):
            celbound.Scene().add_material(**kwargs)
