"""Tangent-space normal maps (docs/python-api.md, ``add_mesh(tangents=)`` and ``add_material(normal_texture=,
normal_strength=)``): the shading normal is Cycles' Normal Map node's, 2·rgb − 1 in the mesh's tangent frame,
mixed with the unbent normal by the strength; every pass and the lighting follow it, and pruning stays exact
(a normal-mapped mesh's normal cones are any direction)."""

from __future__ import annotations

import numpy as np
import pytest

import celbound
from celbound import primitives as prim

from .scenes import analytic_settings, normalize, plane, set_ortho_camera
from .test_pruning import assert_identical, random_mesh, random_rotation, render


def encoded(normal) -> np.ndarray:
    """A 1 x 1 normal map holding a tangent-space normal."""
    return (0.5 * np.asarray(normal, dtype=np.float32) + 0.5).reshape(1, 1, 3)


def flat_scene(texture, strength=1.0, sign=1.0, transform=None, tangent=(1.0, 0.0, 0.0), world=False):
    """A plane facing +z (uv along x and y) seen straight down, under a sun."""
    scene = celbound.Scene()
    scene.set_world(color=(0.0, 0.0, 0.0), strength=0.0)
    p, t, n, uv = plane(2.0)
    tangents = np.tile([*tangent, sign], (len(p), 1))
    mesh = scene.add_mesh(p, t, normals=n, uvs=uv, tangents=tangents)
    mat = scene.add_material(
        base_color=(1.0, 1.0, 1.0),
        normal_texture=texture,
        normal_strength=strength,
        normal_strength_world=world,
    )
    scene.add_instance(mesh, transform=transform, object_id=1, materials=[mat])
    scene.add_light("sun", direction=(0.3, -0.2, -1.0), energy=2.0)
    set_ortho_camera(scene, prim.look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)), 3.0)
    return scene


def seen(result):
    mask = result.passes["object"] == 1
    assert mask.sum() > 500
    return result.passes["normal"][mask], result.passes["lighting"][mask]


def lit(scene):
    return celbound.render(scene, analytic_settings(lighting_pass=True))


def test_a_uniform_normal_map_tilts_the_shading_normal_and_its_lighting():
    """The plane lights as one whose vertex normals are the bent normal."""
    tilt = normalize(np.array([0.4, 0.2, 1.0]))
    normals, lighting = seen(lit(flat_scene(encoded(tilt))))
    np.testing.assert_allclose(normals, np.broadcast_to(tilt, normals.shape), atol=2e-6)
    reference = flat_scene(None)
    p, t, _, uv = plane(2.0)
    reference.set_instance_mesh(0, reference.add_mesh(p, t, normals=np.tile(tilt, (len(p), 1)), uvs=uv))
    _, expected = seen(lit(reference))
    assert lighting.min() > 0.1
    np.testing.assert_allclose(lighting, expected, rtol=1e-5)


@pytest.mark.parametrize(
    "strength,world,tangent,expected",
    [
        (0.0, False, (1, 0, 0), (0.0, 0.0, 1.0)),  # no bend at all
        (1.0, False, (0, 1, 0), (0.0, 0.6, 0.8)),  # the tangent along y carries x there
        (0.5, False, (1, 0, 0), normalize(np.array([0.3, 0.0, 0.9]))),  # x, y halved, z half way to 1
        (2.0, False, (1, 0, 0), normalize(np.array([1.2, 0.0, 0.8]))),  # x, y doubled, z as it is
        (2.0, True, (1, 0, 0), normalize(np.array([1.2, 0.0, 0.6]))),  # Blender 3.x: N + (n' − N)·2
        (0.0, True, (1, 0, 0), (0.0, 0.0, 1.0)),
    ],
)
def test_strength_and_tangent(strength, world, tangent, expected):
    """Cycles applies the strength to the map's tangent components from Blender 4 on; Blender 3.x's mixes the
    bent and unbent world normals (normal_strength_world)."""
    scene = flat_scene(encoded((0.6, 0.0, 0.8)), strength=strength, tangent=tangent, world=world)
    normals, _ = seen(lit(scene))
    np.testing.assert_allclose(normals, np.broadcast_to(expected, normals.shape), atol=2e-6)


def test_the_bitangent_sign_mirrors_the_maps_green():
    texture = encoded((0.0, 0.6, 0.8))
    up, _ = seen(lit(flat_scene(texture, sign=1.0)))
    down, _ = seen(lit(flat_scene(texture, sign=-1.0)))
    np.testing.assert_allclose(up[0], (0.0, 0.6, 0.8), atol=2e-6)
    np.testing.assert_allclose(down[0], (0.0, -0.6, 0.8), atol=2e-6)


def test_an_instance_transform_carries_the_bent_normal_as_a_normal():
    """A rotation about z and a non-uniform scale: the bent normal goes to the world by the normal matrix
    (inverse transpose), as the vertex normals do."""
    m = np.diag([2.0, 0.5, 1.0, 1.0])
    c, s = np.cos(0.7), np.sin(0.7)
    m[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ m[:3, :3]
    local = normalize(np.array([0.5, 0.3, 1.0]))
    normals, _ = seen(lit(flat_scene(encoded(local), transform=m)))
    expected = normalize(np.linalg.inv(m[:3, :3]).T @ local)
    np.testing.assert_allclose(normals, np.broadcast_to(expected, normals.shape), atol=1e-5)


def test_a_back_face_shows_the_bent_normal_turned_to_the_eye():
    tilt = normalize(np.array([0.4, 0.0, 1.0]))
    flip = np.diag([1.0, -1.0, -1.0, 1.0])  # the plane turned over about x: the camera sees its back
    normals, _ = seen(lit(flat_scene(encoded(tilt), transform=flip)))
    np.testing.assert_allclose(normals, np.broadcast_to(-(flip[:3, :3] @ tilt), normals.shape), atol=2e-6)


def test_no_tangents_or_no_map_leave_the_normal_as_it_was():
    texture = encoded(normalize(np.array([0.4, 0.2, 1.0])))
    scene = celbound.Scene()
    p, t, n, uv = plane(2.0)
    mapped = scene.add_material(normal_texture=texture)
    scene.add_instance(scene.add_mesh(p, t, normals=n, uvs=uv), object_id=1, materials=[mapped])
    set_ortho_camera(scene, prim.look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)), 3.0)
    scene.add_light("sun", direction=(0.0, 0.0, -1.0))
    normals, _ = seen(lit(scene))
    np.testing.assert_array_equal(normals, np.broadcast_to((0.0, 0.0, 1.0), normals.shape))


def normal_mapped_scene(seed: int) -> celbound.Scene:
    """Random meshes with random tangents (and signs) under random normal maps, beside plain ones."""
    rng = np.random.default_rng(seed)
    scene = celbound.Scene()
    scene.set_world(color=tuple(rng.uniform(0, 1, size=3)), strength=float(rng.uniform(0.0, 0.5)))
    bumps = rng.normal(size=(8, 8, 3)) * (0.6, 0.6, 0.3) + (0.0, 0.0, 1.0)
    bumpy = scene.add_material(
        base_color=tuple(rng.uniform(0.2, 1.0, size=3)),
        normal_texture=np.clip(0.5 * bumps / np.linalg.norm(bumps, axis=-1, keepdims=True) + 0.5, 0.0, 1.0),
        normal_strength=float(rng.choice([1.0, rng.uniform(0.0, 3.0)])),
    )
    plain = scene.add_material(base_color=tuple(rng.uniform(0.2, 1.0, size=3)), bands=3)
    p, t, n = prim.plane(30.0, 2)
    scene.add_instance(scene.add_mesh(p, t), transform=prim.transform((0, 0, -1.5)), materials=[plain])
    for _ in range(int(rng.integers(2, 6))):
        p, t, n = random_mesh(rng)
        tangents = np.concatenate(
            [rng.normal(size=(len(p), 3)), rng.choice([-1.0, 1.0], size=(len(p), 1))], axis=1
        )
        mesh = scene.add_mesh(p, t, normals=n, uvs=rng.uniform(0, 1, size=(len(p), 2)), tangents=tangents)
        m = np.eye(4)
        m[:3, :3] = random_rotation(rng) @ np.diag(rng.uniform(0.4, 1.5, size=3))
        m[:3, 3] = rng.uniform(-4, 4, size=3) * (1, 1, 0.3)
        scene.add_instance(mesh, transform=m, materials=[bumpy if rng.uniform() < 0.7 else plain])
    for _ in range(int(rng.integers(1, 3))):
        pos = rng.uniform(-6, 6, size=3) * (1, 1, 0) + (0, 0, rng.uniform(2, 8))
        scene.add_light(
            str(rng.choice(["sun", "point"])),
            position=pos,
            direction=-pos,
            energy=float(rng.uniform(1.0, 400.0)),
        )
    scene.set_camera(
        prim.look_at((rng.uniform(-3, 3), -rng.uniform(8, 14), rng.uniform(2, 7)), (0, 0, 0)), lens=35.0
    )
    return scene


@pytest.mark.parametrize("seed", range(8))
def test_exact_equals_off_with_normal_maps(seed):
    scene = normal_mapped_scene(seed)
    kw = dict(width=80, height=60, bands=3, shadows=True, bounces=1, seed=seed)
    kw |= [dict(), dict(hierarchy="octree"), dict(prune_order="best_first"), dict(packets=False)][seed % 4]
    off = render(scene, pruning="off", **kw)
    assert_identical(off, render(scene, pruning="exact", **kw))
    if seed % 4 == 3:  # one surface at a time and in packets: the same bent normals
        assert_identical(off, render(scene, pruning="off", **(kw | dict(packets=True))))


def test_bad_tangents_and_strengths_are_refused():
    scene = celbound.Scene()
    p, t, n, uv = plane(1.0)
    with pytest.raises(ValueError, match="tangents"):
        scene.add_mesh(p, t, tangents=np.zeros((len(p) - 1, 4)))
    with pytest.raises(ValueError, match="tangents"):
        scene.add_mesh(p, t, tangents=np.full((len(p), 4), np.nan))
    with pytest.raises(ValueError, match="tangents"):
        scene.add_mesh(p, t, tangents=np.zeros((len(p), 3)))
    with pytest.raises(ValueError, match="normal_strength"):
        scene.add_material(normal_texture=encoded((0, 0, 1)), normal_strength=-1.0)
    with pytest.raises(ValueError, match="normal_strength"):
        scene.add_material(normal_strength=float("nan"))
