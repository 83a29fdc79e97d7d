"""Visibility and shadow rays against a brute-force numpy ray caster: random triangle soups, one mesh and
many instances, orthographic and perspective cameras. A wrong BVH build or traversal (a missed node, the
first hit instead of the nearest, a stale instance transform) shows up as wrong depth or object ids."""

from __future__ import annotations

import math

import celbound
import numpy as np
import pytest

from .scenes import (
    add_object,
    analytic_settings,
    apply,
    dark_scene,
    look_at,
    normalize,
    ortho_rays,
    rotate,
    scale,
    set_ortho_camera,
    translate,
)


def intersect(origins, dirs, tri):
    """Nearest hit of each ray (..., 3) with triangles (T, 3, 3), float64 Moeller-Trumbore.

    Returns (t, index), t = inf and index = -1 where nothing is hit.
    """
    o = origins.reshape(-1, 3)
    d = np.broadcast_to(dirs, origins.shape).reshape(-1, 3)
    best_t = np.full(len(o), np.inf)
    best_i = np.full(len(o), -1)
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    for k in range(len(tri)):
        p = np.cross(d, e2[k])
        det = p @ e1[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o - v0[k]
            u = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1[k])
            v = np.einsum("ij,ij->i", d, q) * inv
            t = q @ e2[k] * inv
        ok = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < best_t)
        best_t[ok] = t[ok]
        best_i[ok] = k
    return best_t.reshape(origins.shape[:-1]), best_i.reshape(origins.shape[:-1])


def random_soup(rng, n, extent=3.0, size=0.8):
    centres = rng.uniform(-extent, extent, size=(n, 1, 3))
    return centres + rng.normal(scale=size, size=(n, 3, 3))


def perspective_rays(cam, W, H, lens=35.0, sensor=36.0):
    f = lens / sensor * max(W, H)
    x = (np.arange(W) + 0.5 - W / 2) / f
    y = -(np.arange(H) + 0.5 - H / 2) / f
    X, Y = np.meshgrid(x, y)
    local = np.stack([X, Y, -np.ones_like(X)], axis=-1)  # depth along the view axis = t for these
    dirs = local @ cam[:3, :3].T
    origins = np.broadcast_to(cam[:3, 3], dirs.shape)
    return origins, dirs


def compare(depth, obj, t_ref, obj_ref, max_mismatch):
    hit_ref = np.isfinite(t_ref)
    assert hit_ref.mean() > 0.2, "test set-up: the soup should cover the view"
    same_hit = np.isfinite(depth) == hit_ref
    both = hit_ref & np.isfinite(depth)
    close = np.zeros_like(same_hit)
    close[both] = np.abs(depth[both] - t_ref[both]) <= 1e-4 * np.maximum(1.0, t_ref[both])
    close[~hit_ref & ~np.isfinite(depth)] = True
    bad = ~(same_hit & close & (obj == obj_ref))
    # Rays through a shared edge or a near-tangent crossing may go either way in float32.
    assert bad.mean() <= max_mismatch, f"{bad.sum()} of {bad.size} pixels disagree with brute force"


@pytest.mark.parametrize("camera", ["orthographic", "perspective"])
def test_triangle_soup_depth_and_ids(camera):
    rng = np.random.default_rng(1234)
    tri = random_soup(rng, 400)
    W, H = 80, 60
    scene = dark_scene()
    positions = tri.reshape(-1, 3)
    triangles = np.arange(len(positions)).reshape(-1, 3)
    add_object(scene, positions, triangles, object_id=5)
    cam = look_at((7.0, -8.0, 6.0), (0.0, 0.0, 0.0))
    if camera == "orthographic":
        set_ortho_camera(scene, cam, 9.0)
        origins, direction = ortho_rays(cam, W, H, 9.0)
        t_ref, _ = intersect(origins, direction, tri)
    else:
        scene.set_camera(transform=cam, type="perspective", lens=35.0, clip_start=0.01, clip_end=1000.0)
        origins, dirs = perspective_rays(cam, W, H)
        t_ref, _ = intersect(origins, dirs, tri)
    res = celbound.render(scene, analytic_settings(W, H))
    obj_ref = np.where(np.isfinite(t_ref), 5, -1)
    compare(res.passes["depth"], res.passes["object"], t_ref, obj_ref, max_mismatch=0.003)


def test_instances_of_several_meshes_against_brute_force():
    rng = np.random.default_rng(99)
    meshes = [random_soup(rng, 30, extent=0.6, size=0.3) for _ in range(3)]
    W, H = 80, 60
    scene = dark_scene()
    mesh_ids = [scene.add_mesh(m.reshape(-1, 3), np.arange(3 * len(m)).reshape(-1, 3)) for m in meshes]
    world_tris, world_obj = [], []
    for k in range(40):
        which = int(rng.integers(3))
        m = (
            translate(rng.uniform(-3, 3, 3))
            @ rotate("z", rng.uniform(0, 2 * math.pi))
            @ rotate("x", rng.uniform(0, 2 * math.pi))
            @ scale(rng.uniform(0.5, 1.5, 3))
        )
        scene.add_instance(mesh_ids[which], transform=m, object_id=100 + k)
        world_tris.append(apply(m, meshes[which].reshape(-1, 3)).reshape(-1, 3, 3))
        world_obj += [100 + k] * len(meshes[which])
    tri = np.concatenate(world_tris)
    cam = look_at((6.0, -7.0, 5.0), (0.0, 0.0, 0.0))
    set_ortho_camera(scene, cam, 8.0)
    origins, direction = ortho_rays(cam, W, H, 8.0)
    t_ref, idx = intersect(origins, direction, tri)
    obj_ref = np.where(idx >= 0, np.asarray(world_obj)[idx], -1)
    res = celbound.render(scene, analytic_settings(W, H))
    compare(res.passes["depth"], res.passes["object"], t_ref, obj_ref, max_mismatch=0.005)
    assert res.stats["triangles"] == 90 and res.stats["triangles_instanced"] == sum(
        len(w) for w in world_tris
    )


def test_shadows_against_brute_force():
    """Sun of energy pi, 2 bands: band 1 where n.l >= 0.5 and the way to the sun is free, else band 0."""
    rng = np.random.default_rng(7)
    soup = random_soup(rng, 120, extent=2.0, size=0.5) + [0.0, 0.0, 1.5]
    ground = np.array([[[-6, -6, 0], [6, -6, 0], [6, 6, 0]], [[-6, -6, 0], [6, 6, 0], [-6, 6, 0]]], float)
    tri = np.concatenate([ground, soup])
    W, H = 64, 64
    scene = dark_scene()
    add_object(scene, tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3))
    sun = normalize((0.3, 0.2, 1.0))
    scene.add_light("sun", direction=tuple(-sun), energy=math.pi)
    cam = look_at((5.0, -6.0, 7.0), (0.0, 0.0, 0.5))
    set_ortho_camera(scene, cam, 9.0)
    res = celbound.render(scene, analytic_settings(W, H, bands=2, shadows=True))

    origins, direction = ortho_rays(cam, W, H, 9.0)
    t, idx = intersect(origins, direction, tri)
    hit = idx >= 0
    p = origins + t[..., None] * direction
    n = normalize(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))[np.maximum(idx, 0)]
    n = np.where((np.einsum("...i,i", n, direction) > 0)[..., None], -n, n)  # facing the camera
    ndotl = np.einsum("...i,i", n, sun)
    ts, _ = intersect(np.where(hit[..., None], p + 1e-6 * n, 0.0), sun, tri)
    lit = np.isinf(ts)
    expected = np.where(hit, ((ndotl >= 0.5) & lit).astype(int), -1)
    robust = np.abs(ndotl - 0.5) > 0.01
    band = res.passes["band"]
    bad = (band != expected) & robust
    assert (expected == 0).sum() > 200 and (expected == 1).sum() > 200
    assert bad.mean() <= 0.01, f"{bad.sum()} pixels disagree with brute-force shadows"
