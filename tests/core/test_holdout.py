"""Holdouts (docs/guide.md, "Holdouts"): an instance added with holdout=True writes (0, 0, 0, 0) and band -1
where it is the visible surface (object and normal passes keep it, no lines are drawn on it), still occludes
what lies behind it and still casts shadows; pruning `exact` stays bit-identical to `off`."""

from __future__ import annotations

import numpy as np

import celbound
from celbound import primitives as prim

from .scenes import plane, uv_sphere
from .test_pruning import assert_identical, render


def holdout_scene(holdout=True, occluder_behind=True, hull=False):
    scene = celbound.Scene()
    mat = scene.add_material(base_color=(1.0, 1.0, 1.0))
    p, t, n, _ = plane(6.0)
    scene.add_instance(scene.add_mesh(p, t, normals=n), object_id=1, materials=[mat])
    p, t, n = uv_sphere(1.0, center=(0.0, 0.0, 1.0), n_lon=48, n_lat=24)
    held = scene.add_material(base_color=(1.0, 1.0, 1.0), hull=hull, hull_width=0.08) if hull else mat
    scene.add_instance(scene.add_mesh(p, t, normals=n), object_id=2, materials=[held], holdout=holdout)
    scene.add_light("sun", direction=(0.6, 0.0, -1.0), energy=3.0)
    scene.set_world(color=(0.2, 0.3, 0.5), strength=0.3)
    scene.set_camera(prim.look_at(np.array([0.0, -8.0, 4.0]), (0, 0, 0.7)), lens=40.0)
    return scene


def test_holdout_is_a_transparent_hole_that_still_shadows():
    kw = dict(width=96, height=72, bands=2, bounces=0)
    normal = render(holdout_scene(False), **kw)
    held = render(holdout_scene(True), **kw)
    sphere = normal.passes["object"] == 2
    assert sphere.sum() > 500
    assert np.array_equal(held.passes["object"], normal.passes["object"]), "it still occludes the plane"
    np.testing.assert_array_equal(held.image[sphere], 0.0)
    assert np.all(held.passes["band"][sphere] == -1)
    assert np.all(held.passes["outline"][sphere] == 0.0)
    # Elsewhere nothing changes: its shadow on the plane is the same shadow (lines at its border aside).
    rest = ~sphere & (normal.passes["outline"] == 0) & (held.passes["outline"] == 0)
    np.testing.assert_array_equal(held.image[rest], normal.image[rest])
    shadow = rest & (normal.passes["object"] == 1) & (normal.passes["band"] == 0)
    assert shadow.sum() > 100, "the holdout casts its shadow"
    assert np.all(held.image[~sphere][..., 3] == 1.0)


def test_a_holdout_draws_no_inverted_hull():
    """A hole draws no lines (docs/guide.md, "Holdouts"), its material's inverted hull neither."""
    kw = dict(width=96, height=72, bands=2, bounces=0)
    shown = render(holdout_scene(False, hull=True), **kw)
    plain = render(holdout_scene(False), **kw)
    assert np.sum(np.any(shown.image != plain.image, axis=-1)) > 50, "the hull must show on a plain sphere"
    held_hull = render(holdout_scene(True, hull=True), **kw)
    held = render(holdout_scene(True), **kw)
    np.testing.assert_array_equal(held_hull.image, held.image)
    np.testing.assert_array_equal(held_hull.passes["outline"], held.passes["outline"])


def test_holdout_with_antialiasing_blends_alpha():
    held = render(holdout_scene(True), width=96, height=72, bands=2, bounces=0, antialias=4, outline=False)
    alpha = held.image[..., 3]
    assert np.any((alpha > 0.0) & (alpha < 1.0)), "edge pixels blend towards the hole"


def test_exact_equals_off_with_a_holdout():
    scene = holdout_scene(True)
    for kw in (
        dict(bands=2, bounces=0),
        dict(bands=3, bounces=1, bounce_samples=8, indirect="path"),
        dict(bands=3, antialias=2),
    ):
        assert_identical(
            render(scene, width=80, height=60, pruning="off", **kw),
            render(scene, width=80, height=60, pruning="exact", **kw),
        )
