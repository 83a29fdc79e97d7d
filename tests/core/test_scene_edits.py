"""Editing a built scene (issue #14/#18): a moved instance renders exactly as a scene built with it there,
whatever the scene had cached (mesh BVHs stay, the top level and the content-keyed caches start again)."""

from __future__ import annotations

import numpy as np
import pytest

import celbound
from celbound import primitives as prim

from .scenes import look_at, rotate, scale, translate
from .test_pruning import assert_identical

MOVED = translate((0.4, -0.3, 0.2)) @ rotate("z", 0.7) @ scale(0.8)


def crowd(moved_to=None, mesh_3=None) -> celbound.Scene:
    """Spheres on a floor in sun and point light; instance 3 at ``moved_to`` and with the mesh ``mesh_3``
    (positions, triangles) if given."""
    scene = celbound.Scene()
    positions, triangles, normals = prim.uv_sphere(0.6, segments=24, rings=12)
    sphere = scene.add_mesh(positions, triangles, normals=normals)
    floor = scene.add_mesh(
        np.array([(-6, -6, 0), (6, -6, 0), (6, 6, 0), (-6, 6, 0)], dtype=np.float32),
        np.array([(0, 1, 2), (0, 2, 3)], dtype=np.int32),
    )
    red = scene.add_material(base_color=(0.9, 0.2, 0.1), bands=3)
    blue = scene.add_material(base_color=(0.1, 0.3, 0.9))
    scene.add_instance(floor, materials=[blue])
    for k, x in enumerate((-2.0, -0.5, 1.0, 2.5)):
        where = translate((x, 0.3 * k, 0.6))
        if k == 2 and moved_to is not None:
            where = moved_to
        mesh = sphere if k != 2 or mesh_3 is None else scene.add_mesh(*mesh_3)
        scene.add_instance(mesh, transform=where, materials=[red if k % 2 else blue])
    scene.add_light("sun", energy=3.0, direction=(0.3, 0.5, -1.0))
    scene.add_light("point", energy=400.0, position=(2.0, -3.0, 4.0))
    scene.set_camera(look_at((0.0, -9.0, 4.0), (0.3, 0.0, 0.5)), lens=35.0)
    return scene


def settings(pruning: str) -> celbound.RenderSettings:
    return celbound.RenderSettings(width=96, height=64, bands=3, pruning=pruning, threads=2, seed=3)


@pytest.mark.parametrize("pruning", ["off", "exact"])
def test_a_moved_instance_renders_as_a_scene_built_with_it_there(pruning):
    edited = crowd()
    before = celbound.render(edited, settings(pruning))  # fills the BVHs and the caches
    edited.set_instance_transform(3, MOVED)  # instance 3: the third sphere (0 is the floor)
    after = celbound.render(edited, settings(pruning))
    fresh = crowd(moved_to=MOVED)
    expected = celbound.render(fresh, settings(pruning))
    assert_identical(after, expected)
    if pruning == "exact":
        assert np.array_equal(after.passes["prune"], expected.passes["prune"])
    for key in ("rays_primary", "rays_shadow", "rays_bounce", "shading_invocations", "nodes_pruned"):
        assert after.stats[key] == expected.stats[key], key
    assert after.stats["bvh_nodes"] == expected.stats["bvh_nodes"]
    assert not np.array_equal(before.image, after.image)


@pytest.mark.parametrize("pruning", ["off", "exact"])
def test_an_instance_given_another_mesh_renders_as_a_scene_built_with_it(pruning):
    box_p, box_t, _ = prim.box((0.9, 0.9, 0.9))
    edited = crowd()
    celbound.render(edited, settings(pruning))
    edited.set_instance_mesh(3, edited.add_mesh(box_p, box_t))
    expected_scene = crowd(mesh_3=(box_p, box_t))
    assert_identical(
        celbound.render(edited, settings(pruning)), celbound.render(expected_scene, settings(pruning))
    )
    with pytest.raises(ValueError, match="mesh"):
        edited.set_instance_mesh(3, 99)
    with pytest.raises(ValueError, match="instance"):
        edited.set_instance_mesh(99, 0)


def test_bad_moves_are_refused_and_change_nothing():
    scene = crowd()
    first = celbound.render(scene, settings("exact"))
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match="transform"):
        scene.set_instance_transform(1, bad)
    flat = np.zeros((4, 4))  # affine, with a zero linear part
    flat[3, 3] = 1.0
    with pytest.raises(ValueError, match="singular"):
        scene.set_instance_transform(1, flat)
    with pytest.raises(ValueError, match="last row"):
        scene.set_instance_transform(1, np.zeros((4, 4)))
    with pytest.raises(ValueError, match="instance"):
        scene.set_instance_transform(5, np.eye(4))
    with pytest.raises(ValueError, match="instance"):
        scene.set_instance_transform(-1, np.eye(4))
    with pytest.raises(ValueError, match="transform"):
        scene.set_instance_transform(1, np.eye(3))
    assert_identical(celbound.render(scene, settings("exact")), first)


def test_pruning_suspended_reason_is_the_renders_rule():
    reason = celbound.pruning_suspended_reason
    assert reason(celbound.RenderSettings()) is None
    assert reason(celbound.RenderSettings(pruning="off", per_light_bands=True)) is None
    assert reason(celbound.RenderSettings(per_light_bands=True)) == "per-light bands"
    assert reason(celbound.RenderSettings(lighting_pass=True)) == "the lighting pass"
    assert "and" in reason(celbound.RenderSettings(lighting_pass=True, per_light_bands=True))
    scene = crowd()
    for kw in (
        {},
        {"per_light_bands": True},
        {"lighting_pass": True},
        {"pruning": "off", "lighting_pass": True},
    ):
        st = settings("exact")
        for k, v in kw.items():
            setattr(st, k, v)
        out = celbound.render(scene, st)
        assert out.stats["pruning_suspended"] == (reason(st) is not None), kw


def test_material_defaults_come_from_the_core():
    d = celbound.material_defaults()
    scene = celbound.Scene()
    assert scene.add_material() == 0
    assert np.allclose(d["base_color"], 0.8) and np.allclose(d["shade_color"], 0.32)
    assert d["hull_width"] == pytest.approx(0.02) and d["bands"] == 0 and d["receives_shadows"] is True
