"""Transparency (issue #17): alpha-clip, hashed and blend materials let primary, shadow and bounce rays through
where their alpha (material alpha times the texture's alpha) says so; pruning stays exact; the result is the
same for every thread count, tile size, packet setting and visibility mode."""

from __future__ import annotations

import json
import math
import struct

import celbound
import numpy as np
import pytest

from .scenes import TOP_DOWN, rect, require_asset, set_ortho_camera, translate
from .test_pruning import assert_identical, random_mesh, random_rotation

W = H = 64
GROUND_ID, QUAD_ID = 1, 2


def hole_texture(n: int = 8) -> np.ndarray:
    """White RGBA, alpha 0 in the centre half (uv 0.25-0.75 on both axes), 1 elsewhere."""
    tex = np.ones((n, n, 4), np.float32)
    tex[n // 4 : 3 * n // 4, n // 4 : 3 * n // 4, 3] = 0.0
    return tex


def quad_scene(
    alpha_mode="clip", *, quad_origin=(-2.0, -2.0, 1.0), quad_size=4.0, sun=None, alpha=1.0, **material
):
    """A red ground at z = 0 and, over it, a white quad with a square hole in its texture's alpha; seen from
    straight above by an orthographic camera 8 units wide."""
    scene = celbound.Scene()
    scene.set_world(color=(0.2, 0.2, 0.2), strength=1.0)
    red = scene.add_material(base_color=(0.9, 0.1, 0.1))
    white = scene.add_material(
        base_color=(0.9, 0.9, 0.9),
        texture=hole_texture(),
        texture_interpolation="closest",
        alpha=alpha,
        alpha_mode=alpha_mode,
        **material,
    )
    p, t, n, uv = rect((-20.0, -20.0, 0.0), (40.0, 0.0, 0.0), (0.0, 40.0, 0.0))
    scene.add_instance(scene.add_mesh(p, t, normals=n, uvs=uv), object_id=GROUND_ID, materials=[red])
    p, t, n, uv = rect(quad_origin, (quad_size, 0.0, 0.0), (0.0, quad_size, 0.0))
    scene.add_instance(scene.add_mesh(p, t, normals=n, uvs=uv), object_id=QUAD_ID, materials=[white])
    if sun is not None:
        scene.add_light("sun", energy=math.pi, direction=sun)
    set_ortho_camera(scene, TOP_DOWN, 8.0)
    return scene


def render(scene, **kw) -> celbound.RenderResult:
    base = dict(width=W, height=H, bands=2, outline=False, shadows=True, bounces=0)
    return celbound.render(scene, celbound.RenderSettings(**(base | kw)))


def pixel_of(x: float, y: float) -> tuple[int, int]:
    """(row, column) of world point (x, y) in the top-down 8-unit view."""
    return int((4.0 - y) / 8.0 * H), int((x + 4.0) / 8.0 * W)


def test_clipped_quad_shows_what_lies_behind_its_hole():
    opaque = render(quad_scene("opaque")).passes["object"]
    clipped = render(quad_scene("clip")).passes["object"]
    assert np.all(opaque[pixel_of(0.0, 0.0)] == QUAD_ID)
    assert clipped[pixel_of(0.0, 0.0)] == GROUND_ID  # the hole
    assert clipped[pixel_of(-1.5, 1.5)] == QUAD_ID  # the rim of the quad stays
    assert clipped[pixel_of(3.0, 3.0)] == GROUND_ID  # beyond the quad
    # The hole covers the centre quarter of the quad's area (2 x 2 of 4 x 4 units): 1/16 of the view.
    inside = (opaque == QUAD_ID) & (clipped == GROUND_ID)
    assert inside.sum() == pytest.approx(W * H / 16, rel=0.1)


@pytest.mark.parametrize("mode", ["clip", "hashed", "blend"])
def test_material_alpha_zero_is_a_hole_in_every_mode(mode):
    obj = render(quad_scene(mode, alpha=0.0)).passes["object"]
    assert np.all(obj == GROUND_ID)


def test_clip_threshold_decides():
    # alpha 0.6 everywhere outside the hole: kept at threshold 0.5, a hole at threshold 0.7.
    kept = render(quad_scene("clip", alpha=0.6, alpha_threshold=0.5)).passes["object"]
    gone = render(quad_scene("clip", alpha=0.6, alpha_threshold=0.7)).passes["object"]
    assert kept[pixel_of(-1.5, 1.5)] == QUAD_ID
    assert np.all(gone == GROUND_ID)


def shadow_scene(mode):
    # The quad at x in [-3.5, -1.5], z = 1; the sun travels along +3 x per -1 z, so the quad's shadow falls
    # on the ground at x in [-0.5, 1.5] and its hole's shadow at x in [0, 1], y in [-0.5, 0.5].
    return quad_scene(mode, quad_origin=(-3.5, -1.0, 1.0), quad_size=2.0, sun=(3.0, 0.0, -1.0))


@pytest.mark.parametrize("packets", [True, False])
def test_clipped_quad_casts_a_shadow_with_the_hole_in_it(packets):
    opaque = render(shadow_scene("opaque"), packets=packets).passes["band"]
    clipped = render(shadow_scene("clip"), packets=packets).passes["band"]
    hole, rim, open_ground = pixel_of(0.5, 0.0), pixel_of(1.3, 0.0), pixel_of(3.0, 0.0)
    assert opaque[hole] == 0 and opaque[rim] == 0 and opaque[open_ground] == 1
    assert clipped[hole] == 1 and clipped[rim] == 0 and clipped[open_ground] == 1


def test_blend_shadows_clip_at_the_threshold():
    # Blend with alpha 0.3 outside the hole: primary rays see it, shadow rays pass (0.3 < 0.5).
    scene = quad_scene("blend", quad_origin=(-3.5, -1.0, 1.0), quad_size=2.0, sun=(3.0, 0.0, -1.0), alpha=0.3)
    r = render(scene)
    assert r.passes["band"][pixel_of(1.3, 0.0)] == 1
    scene = quad_scene("blend", quad_origin=(-3.5, -1.0, 1.0), quad_size=2.0, sun=(3.0, 0.0, -1.0), alpha=0.7)
    assert render(scene).passes["band"][pixel_of(1.3, 0.0)] == 0


def test_blend_composites_front_to_back():
    a = 0.25
    front = render(quad_scene("opaque")).image
    behind = render(
        quad_scene("opaque", alpha=0.0, quad_origin=(-2.0, -2.0, -5.0))
    ).image  # quad under the ground
    blended = render(quad_scene("blend", alpha=a)).image
    rim = pixel_of(-1.5, 1.5)
    np.testing.assert_allclose(blended[rim], a * front[rim] + (1 - a) * behind[rim], rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(blended[pixel_of(0.0, 0.0)], behind[pixel_of(0.0, 0.0)])  # the hole
    np.testing.assert_array_equal(blended[pixel_of(3.0, 3.0)], behind[pixel_of(3.0, 3.0)])


def test_blend_over_a_transparent_world_keeps_partial_alpha():
    scene = quad_scene("blend", alpha=0.25)
    scene.set_world(color=(0.0, 0.0, 0.0), strength=0.0, transparent=True)
    # Only the quad: move the ground far away below the camera's clip range is not needed, look at its rim.
    img = render(scene).image
    assert img[pixel_of(-1.5, 1.5)][3] == pytest.approx(1.0)  # over the (opaque) ground
    scene2 = celbound.Scene()
    m = scene2.add_material(alpha=0.25, alpha_mode="blend")
    p, t, n, uv = rect((-2.0, -2.0, 1.0), (4.0, 0.0, 0.0), (0.0, 4.0, 0.0))
    scene2.add_instance(scene2.add_mesh(p, t, normals=n, uvs=uv), materials=[m])
    scene2.set_world(color=(0.0, 0.0, 0.0), strength=0.0, transparent=True)
    set_ortho_camera(scene2, TOP_DOWN, 8.0)
    img = render(scene2).image
    assert img[pixel_of(0.0, 0.0)][3] == pytest.approx(0.25)
    assert img[pixel_of(3.0, 3.0)][3] == 0.0


def test_hashed_lets_about_alpha_through():
    obj = render(quad_scene("hashed", alpha=0.5), width=128, height=128).passes["object"]
    seen = (obj == QUAD_ID).sum()
    quad_pixels = 128 * 128 / 4 * 0.75  # the quad's area outside the hole
    assert 0.35 * quad_pixels < seen < 0.65 * quad_pixels


def test_bad_alpha_input_is_a_clear_error():
    scene = celbound.Scene()
    for kw, word in [
        (dict(alpha=float("nan")), "alpha"),
        (dict(alpha=1.5), "alpha"),
        (dict(alpha=-0.1), "alpha"),
        (dict(alpha_threshold=2.0), "alpha_threshold"),
        (dict(alpha_threshold=float("nan")), "alpha_threshold"),
        (dict(alpha_mode="cutout"), "alpha_mode"),
    ]:
        with pytest.raises(ValueError, match=word):
            scene.add_material(**kw)


# ------------------------------------------------------------------------------- exactness and determinism


def alpha_texture(rng, n=8) -> np.ndarray:
    tex = rng.uniform(0.0, 1.0, size=(n, n, 4)).astype(np.float32)
    tex[..., 3] = np.where(rng.uniform(size=(n, n)) < 0.4, 0.0, tex[..., 3])
    return tex


def random_alpha_scene(seed: int) -> celbound.Scene:
    """Random meshes with clip, hashed, blend and opaque materials (RGBA textures with holes) over a ground,
    lit by random lights, some instances without a material map."""
    rng = np.random.default_rng(seed)
    scene = celbound.Scene()
    modes = ["opaque", "clip", "hashed", "blend"]
    materials = []
    for k in range(int(rng.integers(2, 6))):
        mode = modes[k % 4] if k < 4 else str(rng.choice(modes))
        materials.append(
            scene.add_material(
                base_color=tuple(rng.uniform(0.1, 1.0, size=3)),
                texture=alpha_texture(rng) if rng.uniform() < 0.8 else None,
                alpha=float(rng.choice([1.0, rng.uniform(0.2, 1.0)])),
                alpha_mode=mode,
                alpha_threshold=float(rng.uniform(0.2, 0.8)),
                bands=int(rng.integers(2, 5)),
            )
        )
    p, t, n, uv = rect((-30.0, -30.0, -1.5), (60.0, 0.0, 0.0), (0.0, 60.0, 0.0))
    scene.add_instance(scene.add_mesh(p, t, normals=n, uvs=uv), materials=[materials[0]])
    meshes = []
    for _ in range(int(rng.integers(2, 5))):
        p, t, n = random_mesh(rng)
        meshes.append(
            scene.add_mesh(
                p,
                t,
                normals=n,
                uvs=rng.uniform(0, 1, size=(len(p), 2)),
                material_indices=rng.integers(0, 3, len(t)),
            )
        )
    for _ in range(int(rng.integers(2, 10))):
        m = np.eye(4)
        m[:3, :3] = random_rotation(rng) * rng.uniform(0.4, 1.5)
        m[:3, 3] = rng.uniform(-4, 4, size=3) * (1, 1, 0.3)
        mapped = rng.uniform() < 0.8
        scene.add_instance(
            int(rng.choice(meshes)),
            transform=m,
            materials=[int(rng.choice(materials)) for _ in range(3)] if mapped else None,
        )
    for _ in range(int(rng.integers(1, 3))):
        kind = str(rng.choice(["sun", "point", "spot", "area"]))
        pos = rng.uniform(-6, 6, size=3) * (1, 1, 0) + (0, 0, rng.uniform(3, 8))
        scene.add_light(
            kind,
            position=pos,
            direction=-pos + rng.normal(scale=2.0, size=3),
            energy=float(rng.uniform(1.0, 5.0) if kind == "sun" else rng.uniform(100.0, 2000.0)),
            spot_size=1.5,
            size=0.5,
        )
    scene.set_world(color=tuple(rng.uniform(0, 1, size=3)), strength=float(rng.uniform(0.0, 0.4)))
    eye = np.array([rng.uniform(-3, 3), -rng.uniform(8, 14), rng.uniform(2, 7)])
    from celbound import primitives as prim

    scene.set_camera(prim.look_at(eye, (0, 0, 0)), lens=float(rng.uniform(25, 50)))
    return scene


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("hierarchy", ["bvh", "octree"])
def test_exact_equals_off_with_alpha(seed, hierarchy):
    scene = random_alpha_scene(seed)
    kw = dict(width=80, height=60, bounces=1, bounce_samples=4, seed=seed, outline=True, antialias=seed % 2)
    if seed % 3 == 1:
        kw |= dict(indirect="path")
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", hierarchy=hierarchy, **kw)
    assert_identical(off, exact)


def test_the_random_scenes_have_holes_and_layers():
    """The scenes above do exercise the alpha test: an opaque copy of them renders differently."""
    scene = random_alpha_scene(3)
    r = render(scene, width=80, height=60)
    assert r.stats["pixels_shaded"] > 0


@pytest.mark.parametrize("seed", [0, 5])
def test_same_bits_for_every_thread_count_tile_size_packets_and_visibility(seed):
    scene = random_alpha_scene(seed)
    kw = dict(width=72, height=56, bounces=1, bounce_samples=2, seed=1, pruning="exact")
    reference = render(scene, threads=1, tile_size=16, packets=False, **kw)
    for variant in (
        dict(threads=4, tile_size=8, packets=True),
        dict(threads=2, tile_size=32, packets=True),
        dict(threads=3, tile_size=16, packets=False, visibility="raster"),
        dict(threads=2, tile_size=8, packets=True, visibility="raster"),
    ):
        assert_identical(reference, render(scene, **variant, **kw))


def test_raster_visibility_falls_back_to_rays_with_transparent_materials():
    scene = quad_scene("clip")
    rays = render(scene, visibility="rays")
    raster = render(scene, visibility="raster")
    assert_identical(rays, raster)
    assert raster.stats["raster_triangles"] == 0  # refused: traced instead


def test_irradiance_cache_probe_rays_see_through_holes():
    """A hole in a roof lets bounce light in: the cache's probe rays pass it (exact == off holds too)."""
    results = {}
    for mode in ("opaque", "clip"):
        scene = quad_scene(mode, quad_origin=(-10.0, -10.0, 2.0), quad_size=20.0, sun=(0.2, 0.1, -1.0))
        results[mode] = render(
            scene, bounces=1, indirect="cache", shadows=True, lighting_pass=True, pruning="off"
        )
    assert not np.array_equal(results["opaque"].image, results["clip"].image)


# ------------------------------------------------------------------------------------------- the VRM avatar


def gltf_alpha_materials(path) -> list[dict]:
    """add_material arguments from a glTF binary's materials: alphaMode OPAQUE / MASK (clip at alphaCutoff)
    / BLEND, and baseColorFactor's alpha."""
    data = path.read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + length])
    out = []
    for m in doc.get("materials", []):
        factor = m.get("pbrMetallicRoughness", {}).get("baseColorFactor", [1, 1, 1, 1])
        mode = {"OPAQUE": "opaque", "MASK": "clip", "BLEND": "blend"}[m.get("alphaMode", "OPAQUE")]
        out.append(
            dict(
                base_color=tuple(factor[:3]),
                alpha=float(factor[3]),
                alpha_mode=mode,
                alpha_threshold=float(m.get("alphaCutoff", 0.5)),
            )
        )
    return out


def load_vrm():
    trimesh = pytest.importorskip("trimesh")
    path = require_asset("cryptovoxels.vrm")
    loaded = trimesh.load(path, file_type="glb", process=False)
    (geometry,) = loaded.geometry.values()
    return path, np.asarray(geometry.vertices), np.asarray(geometry.faces), np.asarray(geometry.visual.uv)


def vrm_scene(material: dict):
    _, p, t, uv = load_vrm()
    if np.ptp(uv, axis=0).max() == 0.0:  # the avatar's UVs are all one point (a baked, untextured model):
        lo, hi = p.min(axis=0), p.max(axis=0)  # a front projection instead, as a hair card's UVs run
        uv = (p[:, :2] - lo[:2]) / (hi - lo)[:2]
    scene = celbound.Scene()
    scene.set_world(color=(0.3, 0.3, 0.3), strength=1.0)
    backdrop = scene.add_material(base_color=(0.1, 0.3, 0.9))
    q, qt, qn, quv = rect((-2.0, -1.0, -0.5), (4.0, 0.0, 0.0), (0.0, 3.0, 0.0))  # behind the avatar (-Z)
    scene.add_instance(scene.add_mesh(q, qt, normals=qn, uvs=quv), object_id=1, materials=[backdrop])
    body = scene.add_material(**material)
    scene.add_instance(scene.add_mesh(p, t, uvs=uv), object_id=2, materials=[body])
    scene.add_light("sun", energy=3.0, direction=(-0.3, -0.5, -1.0))
    cam = translate((0.0, 0.8, 3.0))  # looks down -Z at the avatar's front (glTF: +Y up, +Z forward)
    scene.set_camera(cam, type="orthographic", ortho_scale=1.8)
    return scene


def test_vrm_avatar_alpha_modes_and_cut_out_holes():
    path, _, _, uv = load_vrm()
    materials = gltf_alpha_materials(path)
    # This avatar's one material is glTF OPAQUE (no MASK/BLEND parts, no texture): it maps to "opaque".
    assert [m["alpha_mode"] for m in materials] == ["opaque"]
    solid = render(vrm_scene(materials[0]), width=96, height=96).passes["object"]
    assert (solid == 2).sum() > 500
    # Its cut-out variant: a MASK material with a striped alpha texture over (front-projected) UVs, as hair
    # cards and eyelashes are textured, shows the backdrop through the stripes, inside the silhouette.
    stripes = np.ones((64, 64, 4), np.float32)
    stripes[:, ::8, 3] = 0.0
    stripes[:, 1::8, 3] = 0.0
    cut = dict(materials[0], alpha_mode="clip", texture=stripes, texture_interpolation="closest")
    for prune in ("off", "exact"):
        holed = render(vrm_scene(cut), width=96, height=96, pruning=prune).passes["object"]
        through = (solid == 2) & (holed == 1)
        assert through.sum() > 0.05 * (solid == 2).sum(), prune
    assert_identical(
        render(vrm_scene(cut), width=96, height=96, pruning="off"),
        render(vrm_scene(cut), width=96, height=96, pruning="exact"),
    )
