"""Backface culling (Material.backface_culling, Blender's material setting): camera rays pass through back
faces, shadow rays through faces whose back the light sees, bounce and probe rays see both sides. The case
it is for: an inverted hull made by hand (a slightly larger shell, its normals facing inwards) shows only
where it sticks out from its object, as an outline, and shadows its object nowhere."""

from __future__ import annotations

import celbound
import numpy as np
from celbound import primitives as prim

from .test_pruning import assert_identical, render


def sphere_in_a_shell(shell: bool, culling: bool = True) -> celbound.Scene:
    scene = celbound.Scene()
    red = scene.add_material(base_color=(0.9, 0.3, 0.2))
    grey = scene.add_material(base_color=(0.7, 0.7, 0.7))
    ink = scene.add_material(
        base_color=(0.0, 0.0, 0.0), shade_color=(0.0, 0.0, 0.0), backface_culling=culling
    )
    p, t, _ = prim.plane(12.0)
    scene.add_instance(scene.add_mesh(p, t), materials=[grey])
    p, t, n = prim.uv_sphere(1.0, 48, 24)
    body = scene.add_mesh(p, t, normals=n)
    scene.add_instance(body, transform=prim.transform((0, 0, 1)), materials=[red])
    if shell:  # the same sphere, 4% larger, wound the other way: its front faces look inwards
        hull = scene.add_mesh(p * 1.04, t[:, ::-1].copy(), normals=-n)
        scene.add_instance(hull, transform=prim.transform((0, 0, 1)), materials=[ink])
    scene.add_light("sun", direction=(0.4, 0.5, -1.0), energy=3.0)
    scene.set_world(color=(0.4, 0.5, 0.7), strength=0.3)
    scene.set_camera(prim.look_at(np.array([0.0, -6.0, 2.0]), (0, 0, 1), up=(0, 0, 1)))
    return scene


def test_a_hand_made_inverted_hull_draws_an_outline_and_shadows_nothing_of_its_object():
    kw = dict(width=96, height=72, bounces=0, outline=False)
    plain = render(sphere_in_a_shell(False), **kw)
    hulled = render(sphere_in_a_shell(True), **kw)
    body = (plain.passes["object"] == 1) & (hulled.passes["object"] == 1)
    ring = hulled.passes["object"] == 2
    # Inside the silhouette the body renders as without the shell, bit for bit: the shell's near side is
    # culled for the camera, and its inner side for the sun's shadow rays.
    np.testing.assert_array_equal(hulled.image[body], plain.image[body])
    assert np.count_nonzero(plain.passes["object"] == 1) - np.count_nonzero(body) == 0
    # The shell shows as a ring around the silhouette, black, and nowhere inside it.
    assert 40 < np.count_nonzero(ring) < 400 and np.all(hulled.image[ring][:, :3] == 0.0)
    assert not np.any(ring & (plain.passes["object"] == 1))
    # Without culling the shell hides the body altogether.
    opaque = render(sphere_in_a_shell(True, culling=False), **kw)
    assert np.count_nonzero(opaque.passes["object"] == 1) == 0


def test_culling_keeps_pruning_exact_and_every_traversal_alike():
    scene = sphere_in_a_shell(True)
    for kw in (
        dict(bands=2, bounces=0),
        dict(bands=3, bounces=1),
        dict(bands=3, bounces=1, indirect="path", bounce_samples=4),
    ):
        off = render(scene, width=64, height=48, pruning="off", **kw)
        assert_identical(off, render(scene, width=64, height=48, pruning="exact", **kw))
        assert_identical(off, render(scene, width=64, height=48, pruning="off", packets=False, **kw))
    aa = dict(width=64, height=48, bands=2, antialias=4)
    assert_identical(render(scene, pruning="off", **aa), render(scene, pruning="exact", **aa))
