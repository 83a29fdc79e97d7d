"""The render call's contract: image layout, passes, stats, determinism, callbacks, instancing, materials,
textures and cameras (docs/python-api.md)."""

from __future__ import annotations

import functools
import math
import threading
import warnings

import celbound
import numpy as np
import pytest

from .scenes import (
    TOP_DOWN,
    add_object,
    analytic_settings,
    box,
    lit_scene,
    look_at,
    mask_centroid,
    plane,
    project_perspective,
    rect,
    rotate,
    scale,
    set_ortho_camera,
    translate,
    uv_sphere,
)

PASS_SPECS = {
    "depth": ((), np.float32),
    "normal": ((3,), np.float32),
    "band": ((), np.int32),
    "outline": ((), np.float32),
    "object": ((), np.int32),
}

STAT_KEYS = [
    "time_build",
    "time_visibility",
    "time_shading",
    "time_outline",
    "time_total",
    "rays_primary",
    "pixels_culled",
    "tiles_culled",
    "rays_shadow",
    "rays_bounce",
    "shading_invocations",
    "triangles",
    "triangles_instanced",
    "triangles_degenerate",
    "bvh_nodes",
    "memory_bytes",
    "threads",
]


def ambient_scene(transparent=True):
    """Lit by the world alone at L = 1.5 (> 1, so every surface is in its top band, value 1)."""
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.5, transparent=transparent)
    return scene


# ---------------------------------------------------------------------------------------------- layout


def test_image_shape_dtype_and_top_row_first():
    W, H = 64, 48
    scene = ambient_scene()
    # A quad in the upper right quadrant of a top-down orthographic view (view is 8 x 6 units).
    qp, qt, _, _ = rect((0.5, 0.5, 0.0), (2.5, 0.0, 0.0), (0.0, 2.0, 0.0))
    add_object(scene, qp, qt)
    set_ortho_camera(scene, TOP_DOWN, 8.0)
    res = celbound.render(scene, analytic_settings(W, H))
    img = res.image
    assert isinstance(img, np.ndarray) and img.shape == (H, W, 4) and img.dtype == np.float32
    hit = res.passes["object"] >= 0
    rows, cols = np.nonzero(hit)
    assert len(rows) > 0
    assert rows.max() < H // 2, "the object is in the upper half of the view: top rows come first"
    assert cols.min() >= W // 2, "the object is right of the centre"
    # The image agrees with the object pass: transparent background, opaque object.
    np.testing.assert_array_equal(img[..., 3], hit.astype(np.float32))
    # Edges of the quad (x in [0.5, 3], y in [0.5, 2.5]; 8 px per unit): exact pixel coverage.
    assert (cols.min(), cols.max() + 1) == (32 + 4, 32 + 24)
    assert (rows.min(), rows.max() + 1) == (24 - 20, 24 - 4)


def test_passes_keys_shapes_dtypes_and_background_values():
    W, H = 40, 30
    res = celbound.render(
        lit_scene(), analytic_settings(W, H, shadows=True, bounces=1, bounce_samples=2, outline=True)
    )
    for key, (tail, dtype) in PASS_SPECS.items():
        assert key in res.passes, key
        arr = res.passes[key]
        assert arr.shape == (H, W) + tail and arr.dtype == dtype, (key, arr.shape, arr.dtype)
    obj, depth, normal, band = (res.passes[k] for k in ("object", "depth", "normal", "band"))
    bg = obj == -1
    assert bg.any() and (~bg).any()
    assert np.all(np.isposinf(depth[bg])) and np.all(np.isfinite(depth[~bg])) and np.all(depth[~bg] > 0)
    np.testing.assert_array_equal(normal[bg], 0.0)
    np.testing.assert_allclose(np.linalg.norm(normal[~bg], axis=-1), 1.0, atol=1e-4)
    assert np.all(band[bg] == -1) and np.all(band[~bg] >= 0)
    assert set(np.unique(res.passes["outline"])) <= {0.0, 1.0}
    assert np.all(np.isfinite(res.image))


@pytest.mark.parametrize("flip_winding", [False, True])
def test_depth_and_normal_pass_values(flip_winding):
    """Depth is the distance along the view axis; the normal pass faces the camera whatever the winding."""
    scene = ambient_scene()
    pp, pt, _, _ = plane(1.0, z=0.0)
    if flip_winding:
        pt = pt[:, ::-1].copy()
    add_object(scene, pp, pt)
    tp, tt, _, _ = plane(0.5, z=2.5, center=(0.0, 0.0))
    add_object(scene, tp, tt)
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    res = celbound.render(scene, analytic_settings(32, 32))
    depth, normal, obj = res.passes["depth"], res.passes["normal"], res.passes["object"]
    inner = depth < 9.0
    assert inner.sum() == 8 * 8  # the raised square: 1 unit at 8 px per unit
    np.testing.assert_allclose(depth[inner], 7.5, rtol=1e-5)
    outer = (obj >= 0) & ~inner
    assert outer.sum() == 16 * 16 - 8 * 8
    np.testing.assert_allclose(depth[outer], 10.0, rtol=1e-5)
    np.testing.assert_allclose(normal[obj >= 0], np.broadcast_to([0.0, 0.0, 1.0], (16 * 16, 3)), atol=1e-6)


def test_scene_counts():
    scene = celbound.Scene()
    assert (
        scene.mesh_count,
        scene.instance_count,
        scene.material_count,
        scene.light_count,
        scene.triangle_count,
    ) == (0, 0, 0, 0, 0)
    sp, st, sn = uv_sphere(1.0, n_lon=16, n_lat=8)
    m = scene.add_mesh(sp, st, normals=sn)
    bp, bt = box()
    scene.add_mesh(bp, bt)
    for k in range(3):
        scene.add_instance(m, transform=translate((3.0 * k, 0.0, 0.0)))
    scene.add_material()
    scene.add_light("sun")
    scene.add_light("point", position=(0.0, 0.0, 3.0))
    assert scene.mesh_count == 2
    assert scene.instance_count == 3
    assert scene.material_count == 1
    assert scene.light_count == 2
    assert scene.triangle_count == len(st) + len(bt)  # triangles of the meshes, not of the instances


# ---------------------------------------------------------------------------------------------- stats


def test_stats_keys_and_values():
    W, H = 48, 36
    scene = lit_scene()
    res = celbound.render(
        scene, analytic_settings(W, H, shadows=True, bounces=1, bounce_samples=2, outline=True, threads=2)
    )
    stats = res.stats
    for key in STAT_KEYS:
        assert key in stats, key
        assert isinstance(stats[key], (int, float)) and math.isfinite(stats[key]), (key, stats[key])
        assert stats[key] >= 0, (key, stats[key])
    # One primary ray per pixel, except in tiles whose frustum meets no geometry (image-space pruning).
    assert stats["rays_primary"] + stats["pixels_culled"] == W * H
    n_tris = 2 + 2 * 48 * 23
    assert stats["triangles"] == n_tris == scene.triangle_count
    assert stats["triangles_instanced"] == n_tris
    assert stats["triangles_degenerate"] == 0
    assert stats["bvh_nodes"] > 0
    assert stats["memory_bytes"] > 0
    assert stats["threads"] == 2
    for key in ("time_build", "time_visibility", "time_shading", "time_outline"):
        assert stats[key] <= stats["time_total"] + 1e-6, key
    assert stats["rays_shadow"] > 0  # two lights and shadows on: some pixel needs a shadow ray

    quiet = celbound.render(scene, analytic_settings(W, H, shadows=False, bounces=0))
    assert quiet.stats["rays_shadow"] == 0 and quiet.stats["rays_bounce"] == 0
    assert quiet.stats["threads"] >= 1


# ---------------------------------------------------------------------------------------------- determinism


def _assert_same_result(a, b):
    np.testing.assert_array_equal(a.image, b.image)
    assert a.passes.keys() == b.passes.keys()
    for key in a.passes:
        np.testing.assert_array_equal(a.passes[key], b.passes[key], err_msg=key)


def test_render_is_deterministic_across_runs_and_thread_counts():
    scene = lit_scene()
    kw = dict(shadows=True, bounces=1, bounce_samples=4, outline=True, tile_size=8)
    a = celbound.render(scene, analytic_settings(64, 48, threads=2, **kw))
    b = celbound.render(scene, analytic_settings(64, 48, threads=2, **kw))
    c = celbound.render(scene, analytic_settings(64, 48, threads=1, **kw))
    d = celbound.render(scene, analytic_settings(64, 48, threads=2, **dict(kw, tile_size=16)))
    _assert_same_result(a, b)
    _assert_same_result(a, c)
    _assert_same_result(a, d)


def test_settings_attributes_are_settable_and_unknown_keywords_raise():
    s = celbound.RenderSettings()
    values = dict(
        width=33,
        height=21,
        bands=3,
        quantizer="tau",
        tau=0.125,
        shadows=False,
        bounces=0,
        bounce_samples=3,
        threads=1,
        seed=9,
        outline=False,
        outline_width=2.5,
        outline_width_relative=True,
        outline_depth=False,
        outline_depth_threshold=0.25,
        outline_normal=False,
        outline_angle=0.5,
        outline_object=False,
        outline_material=False,
        tile_size=16,
    )
    for key, value in values.items():
        setattr(s, key, value)
        assert (
            getattr(s, key) == pytest.approx(value) if isinstance(value, float) else getattr(s, key) == value
        )
    s.outline_color = (0.25, 0.5, 1.0)
    assert tuple(s.outline_color) == pytest.approx((0.25, 0.5, 1.0))
    with pytest.raises(TypeError):
        celbound.RenderSettings(widht=10)
    res = celbound.render(lit_scene(), s)
    assert res.image.shape == (21, 33, 4)


# ---------------------------------------------------------------------------------------------- callbacks


@functools.lru_cache(maxsize=None)
def slow_render_size(min_seconds):
    """A square image size at which `slow_settings` takes at least `min_seconds` on this machine.

    The core polls the callbacks every few milliseconds while it works, so a cancel can only be seen in a
    render that lasts a while. A tiny tau keeps pruning from deciding whole regions at once, and the size
    grows until the render is slow enough (or reaches 1024 x 1024).
    """
    size = 64
    while size < 1024:
        res = celbound.render(lit_scene(), slow_settings(size))
        if res.stats["time_total"] >= min_seconds:
            break
        size *= 2
    return size


def slow_settings(size, **kw):
    return analytic_settings(
        size, size, shadows=True, bounces=1, bounce_samples=16, tile_size=8, quantizer="tau", tau=1e-3, **kw
    )


def test_cancel_raises_cancelled_error_and_scene_stays_usable():
    scene = lit_scene()
    settings = slow_settings(slow_render_size(0.1))
    with pytest.raises(celbound.CancelledError):
        celbound.render(scene, settings, cancel=lambda: True)

    calls = []

    def cancel_later():
        calls.append(1)
        return len(calls) > 1

    with pytest.raises(celbound.CancelledError):
        celbound.render(scene, settings, cancel=cancel_later)
    assert len(calls) >= 2

    # Nothing broke: the same scene still renders, and equals a fresh render.
    small = analytic_settings(64, 48, shadows=True, bounces=1, bounce_samples=4, outline=True)
    after = celbound.render(scene, small)
    fresh = celbound.render(lit_scene(), small)
    _assert_same_result(after, fresh)
    never = celbound.render(scene, small, cancel=lambda: False)
    _assert_same_result(after, never)


def test_progress_is_called_on_calling_thread_with_fractions_ending_near_one():
    seen, threads = [], set()

    def progress(fraction):
        seen.append(float(fraction))
        threads.add(threading.get_ident())

    celbound.render(lit_scene(), slow_settings(slow_render_size(0.05)), progress=progress)
    assert seen, "progress was never called"
    assert all(0.0 <= f <= 1.0 for f in seen), seen
    assert seen[-1] >= 0.99, seen[-1]
    assert all(b >= a for a, b in zip(seen, seen[1:])), "progress should not go backwards"
    assert threads == {threading.get_ident()}


def test_callback_exception_propagates():
    def progress(_):
        raise RuntimeError("boom from progress")

    with pytest.raises(RuntimeError, match="boom from progress"):
        celbound.render(lit_scene(), analytic_settings(32, 32), progress=progress)


# ---------------------------------------------------------------------------------------------- instancing


def test_400_instances_share_one_mesh():
    scene = ambient_scene()
    bp, bt = box(half=0.3)
    mesh = scene.add_mesh(bp, bt)
    expected_centre = {}
    W = H = 200
    ortho_scale = 20.0
    for gx in range(20):
        for gy in range(20):
            pos = (gx - 9.5, gy - 9.5, 0.0)
            inst = scene.add_instance(mesh, transform=translate(pos))
            expected_centre[inst] = (W / 2 + pos[0] * W / ortho_scale, H / 2 - pos[1] * W / ortho_scale)
    assert scene.mesh_count == 1 and scene.instance_count == 400
    assert len(set(expected_centre)) == 400
    set_ortho_camera(scene, TOP_DOWN, ortho_scale)
    res = celbound.render(scene, analytic_settings(W, H))
    obj = res.passes["object"]
    ids = set(np.unique(obj).tolist()) - {-1}
    assert ids == set(expected_centre), "object_id = -1 must give each instance its instance id"
    for inst, (cx, cy) in expected_centre.items():
        mask = obj == inst
        assert mask.sum() == 36  # 0.6 units at 10 px per unit: 6 x 6 pixels
        gx, gy = mask_centroid(mask)
        assert abs(gx - cx) < 0.01 and abs(gy - cy) < 0.01, (inst, (gx, gy), (cx, cy))
    assert res.stats["triangles"] == 12
    assert res.stats["triangles_instanced"] == 12 * 400


def test_instance_transform_scale_rotation_and_object_id():
    scene = ambient_scene()
    qp, qt, _, _ = rect((-0.5, -0.25, 0.0), (1.0, 0.0, 0.0), (0.0, 0.5, 0.0))  # 1 x 0.5, centred
    mesh = scene.add_mesh(qp, qt)
    m = translate((2.0, 1.0, 0.0)) @ rotate("z", math.pi / 2) @ scale(2.0)
    scene.add_instance(mesh, transform=m.tolist(), object_id=42)  # nested sequences work too
    set_ortho_camera(scene, TOP_DOWN, 8.0)
    res = celbound.render(scene, analytic_settings(64, 64))
    mask = res.passes["object"] == 42
    assert set(np.unique(res.passes["object"])) == {-1, 42}
    rows, cols = np.nonzero(mask)
    # Scaled to 2 x 1, turned 90 deg: 1 wide, 2 tall, centred at (2, 1) -> 8 x 16 px around (48, 24).
    assert (cols.max() - cols.min() + 1, rows.max() - rows.min() + 1) == (8, 16)
    np.testing.assert_allclose(mask_centroid(mask), (48.0, 24.0), atol=1e-9)


def test_material_slots_map_per_instance():
    scene = ambient_scene()
    red = scene.add_material(base_color=(1.0, 0.0, 0.0))
    green = scene.add_material(base_color=(0.0, 1.0, 0.0))
    blue = scene.add_material(base_color=(0.0, 0.0, 1.0))
    # One mesh: left square slot 0, right square slot 1.
    lp, lt, _, _ = rect((-1.0, -0.5, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    rp, rt, _, _ = rect((0.0, -0.5, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    positions = np.vstack([lp, rp])
    triangles = np.vstack([lt, rt + 4])
    mesh = scene.add_mesh(positions, triangles, material_indices=[0, 0, 1, 1])
    scene.add_instance(mesh, transform=translate((0.0, 2.0, 0.0)), materials=[red, green])
    scene.add_instance(mesh, transform=translate((0.0, 0.0, 0.0)), materials=[blue, red])
    scene.add_instance(mesh, transform=translate((0.0, -2.0, 0.0)))  # slot = scene material id
    set_ortho_camera(scene, TOP_DOWN, 8.0)
    res = celbound.render(scene, analytic_settings(64, 64))
    img = res.image

    def colour_at(x, y):
        return img[int(32 - y * 8), int(32 + x * 8), :3]

    expected = {
        (-0.5, 2.0): (1, 0, 0),
        (0.5, 2.0): (0, 1, 0),
        (-0.5, 0.0): (0, 0, 1),
        (0.5, 0.0): (1, 0, 0),
        (-0.5, -2.0): (1, 0, 0),
        (0.5, -2.0): (0, 1, 0),
    }
    for (x, y), rgb in expected.items():
        np.testing.assert_allclose(colour_at(x + 0.01, y + 0.01), rgb, atol=1e-6, err_msg=str((x, y)))


# ---------------------------------------------------------------------------------------------- textures


def _textured_quad_render(texture, W, H, uv_scale=1.0):
    scene = ambient_scene()
    mat = scene.add_material(base_color=(1.0, 1.0, 1.0), texture=texture)
    qp, qt, _, quv = rect((-1.0, -1.0, 0.0), (2.0, 0.0, 0.0), (0.0, 2.0, 0.0))
    add_object(scene, qp, qt, uvs=quv * uv_scale, materials=[mat], material_indices=[0, 0])
    set_ortho_camera(scene, TOP_DOWN, 2.0)
    return celbound.render(scene, analytic_settings(W, H))


CHECKER = np.array(
    [
        [[1, 0, 0, 1], [0, 1, 0, 1]],  # top row: red, green
        [[0, 0, 1, 1], [1, 1, 0, 1]],
    ],  # bottom row: blue, yellow
    dtype=np.float32,
)


def test_texture_checker_quadrants():
    """uv (0,0) is the bottom-left of the quad; the texture's first row is its top."""
    # 2 x 2 pixels over the quad: pixel centres at uv 0.25 / 0.75 are texel centres, so colours are exact.
    res = _textured_quad_render(CHECKER, 2, 2)
    np.testing.assert_allclose(res.image[..., :3], CHECKER[..., :3], atol=1e-6)
    # A larger view: each quadrant's middle shows its texel (bilinear blending only near the seams).
    res = _textured_quad_render(CHECKER[..., :3].copy(), 64, 64)  # (H, W, 3) textures are accepted
    img = res.image[..., :3]
    for (r, c), (tr, tc) in {(16, 16): (0, 0), (16, 48): (0, 1), (48, 16): (1, 0), (48, 48): (1, 1)}.items():
        # The 2 x 2 pixels around a texel centre are 1/32 texel off it: 3 % of a neighbour blends in.
        np.testing.assert_allclose(
            img[r - 1 : r + 1, c - 1 : c + 1], np.broadcast_to(CHECKER[tr, tc, :3], (2, 2, 3)), atol=0.04
        )
    # Between the texel centres colours blend: the image is not just four flat quadrants.
    assert len(np.unique(img.reshape(-1, 3).round(3), axis=0)) > 16


def test_texture_is_bilinear_and_repeats():
    tex = np.array([[[0, 0, 0, 1], [1, 1, 1, 1]]], dtype=np.float32)  # 1 x 2: black, white
    res = _textured_quad_render(tex, 4, 4)
    # u at pixel centres: 1/8, 3/8, 5/8, 7/8 -> texel coordinates -0.25, 0.25, 0.75, 1.25; with repeat,
    # texel -1 is white and texel 2 is black.
    expected = np.array([0.25, 0.25, 0.75, 0.75])
    np.testing.assert_allclose(res.image[..., 0], np.broadcast_to(expected, (4, 4)), atol=1e-5)
    # uvs scaled by 2: the checker repeats twice across the quad.
    res2 = _textured_quad_render(CHECKER, 4, 4, uv_scale=2.0)
    np.testing.assert_allclose(res2.image[..., :3], np.tile(CHECKER[..., :3], (2, 2, 1)), atol=1e-6)


# ---------------------------------------------------------------------------------------------- cameras


def _small_quad_scene(center=(0.0, 0.0, 0.0), half=0.2):
    scene = ambient_scene()
    qp, qt, _, _ = rect((center[0] - half, center[1] - half, center[2]), (2 * half, 0, 0), (0, 2 * half, 0))
    add_object(scene, qp, qt)
    return scene


@pytest.mark.parametrize("W, H", [(80, 60), (60, 80)])
def test_perspective_optical_axis_and_shift(W, H):
    cam = TOP_DOWN
    for shift_x, shift_y in [(0.0, 0.0), (0.1, 0.0), (0.0, -0.15), (-0.2, 0.1)]:
        scene = _small_quad_scene()
        scene.set_camera(transform=cam, type="perspective", lens=50.0, shift_x=shift_x, shift_y=shift_y)
        res = celbound.render(scene, analytic_settings(W, H))
        mask = res.passes["object"] >= 0
        assert mask.any()
        # Shift moves the view by shift * (larger image dimension) pixels; the object moves the other way.
        expected = (W / 2 - shift_x * max(W, H), H / 2 + shift_y * max(W, H))
        np.testing.assert_allclose(mask_centroid(mask), expected, atol=0.5)


def test_perspective_lens_and_fov():
    W, H = 144, 96
    scene = _small_quad_scene(half=1.0)
    scene.set_camera(transform=TOP_DOWN, type="perspective", lens=50.0, sensor_width=36.0)
    res = celbound.render(scene, analytic_settings(W, H))
    row = res.passes["object"][H // 2] >= 0
    # width 2 at distance 10: 2 * 50 / 36 / 10 of the sensor width -> 40 px
    col0, _ = project_perspective(np.array([-1.0, 0.0, 0.0]), TOP_DOWN, W, H)
    col1, _ = project_perspective(np.array([1.0, 0.0, 0.0]), TOP_DOWN, W, H)
    assert col1 - col0 == pytest.approx(40.0)
    assert abs(row.sum() - 40) <= 1
    fov = 2.0 * math.atan(36.0 / (2.0 * 50.0))
    scene.set_camera(transform=TOP_DOWN, type="perspective", lens=10.0, fov=fov)  # fov overrides lens
    res_fov = celbound.render(scene, analytic_settings(W, H))
    assert np.mean(res_fov.passes["object"] != res.passes["object"]) < 0.002


@pytest.mark.parametrize("W, H", [(128, 96), (96, 128)])
def test_orthographic_scale_is_the_width_of_the_larger_dimension(W, H):
    scene = _small_quad_scene(half=1.0)
    set_ortho_camera(scene, TOP_DOWN, 8.0)
    res = celbound.render(scene, analytic_settings(W, H))
    mask = res.passes["object"] >= 0
    px = 2.0 / 8.0 * max(W, H)  # width 2 of a view 8 wide along the larger dimension
    assert mask[H // 2].sum() == px and mask[:, W // 2].sum() == px
    np.testing.assert_allclose(mask_centroid(mask), (W / 2, H / 2), atol=1e-9)


def _gl_perspective(fov_x, aspect, near, far):
    tx = math.tan(fov_x / 2)
    ty = tx / aspect
    return np.array(
        [
            [1 / tx, 0, 0, 0],
            [0, 1 / ty, 0, 0],
            [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
            [0, 0, -1, 0],
        ]
    )


def _gl_ortho(width, height, near, far):
    return np.array(
        [
            [2 / width, 0, 0, 0],
            [0, 2 / height, 0, 0],
            [0, 0, -2 / (far - near), -(far + near) / (far - near)],
            [0, 0, 0, 1],
        ]
    )


@pytest.mark.parametrize("camera_type", ["perspective", "orthographic"])
def test_set_camera_matrices_matches_set_camera(camera_type):
    W, H = 96, 64
    cam = look_at((5.0, -6.0, 4.0), (0.0, 0.0, 0.5))
    near, far = 0.1, 100.0
    a, b = lit_scene(), lit_scene()
    if camera_type == "perspective":
        a.set_camera(transform=cam, type="perspective", lens=35.0, clip_start=near, clip_end=far)
        proj = _gl_perspective(2 * math.atan(36.0 / (2 * 35.0)), W / H, near, far)
    else:
        a.set_camera(transform=cam, type="orthographic", ortho_scale=7.0, clip_start=near, clip_end=far)
        proj = _gl_ortho(7.0, 7.0 * H / W, near, far)
    b.set_camera_matrices(np.linalg.inv(cam), proj)
    settings = analytic_settings(W, H, shadows=True)
    ra, rb = celbound.render(a, settings), celbound.render(b, settings)
    # The two descriptions reach the rays through different float paths: a pixel whose centre lies on an
    # edge may flip, nothing more.
    assert np.mean(ra.passes["object"] != rb.passes["object"]) < 0.005
    assert np.mean(np.any(np.abs(ra.image - rb.image) > 1e-3, axis=-1)) < 0.01


@pytest.mark.parametrize("near, far", [(1e-3, 1e5), (1e-4, 1e4), (0.1, 1e7), (1e-5, 100.0), (1e-2, 1e12)])
def test_matrices_of_a_wide_clip_range_frame_the_scene_as_set_camera_does(near, far):
    """Blender's float32 matrices of a 1 mm to 100 km clip range: composed and inverted in float they gave a
    blank image (the far plane's point came out of a nearly singular inverse) or one moved by pixels; a far
    plane the float matrix rounds to infinity (P[2][2] = -1) leaves the rays unbounded."""
    W, H = 96, 64
    cam = look_at((5.0, -6.0, 4.0), (0.0, 0.0, 0.5))
    a, b = lit_scene(), lit_scene()
    a.set_camera(transform=cam, type="perspective", lens=35.0, clip_start=near, clip_end=min(far, 1e9))
    proj = _gl_perspective(2 * math.atan(36.0 / (2 * 35.0)), W / H, near, far).astype(np.float32)
    b.set_camera_matrices(np.linalg.inv(cam).astype(np.float32), proj)
    settings = analytic_settings(W, H, shadows=True)
    ra, rb = celbound.render(a, settings), celbound.render(b, settings)
    assert (ra.passes["object"] >= 0).sum() > 1000
    assert np.mean(ra.passes["object"] != rb.passes["object"]) < 0.005
    assert np.mean(np.any(np.abs(ra.image - rb.image) > 1e-3, axis=-1)) < 0.01


@pytest.mark.parametrize(
    "W, H, fit, sensor_kw, focal_px",
    [
        (144, 96, "vertical", dict(sensor_height=24.0), 50.0 / 24.0 * 96),
        (96, 144, "horizontal", dict(sensor_width=36.0), 50.0 / 36.0 * 96),
        (144, 96, "horizontal", dict(sensor_width=18.0), 50.0 / 18.0 * 144),
    ],
)
def test_perspective_sensor_fit(W, H, fit, sensor_kw, focal_px):
    """sensor_fit names the image dimension that the sensor size (and shift) refer to."""
    scene = _small_quad_scene(half=1.0)
    scene.set_camera(transform=TOP_DOWN, type="perspective", lens=50.0, sensor_fit=fit, **sensor_kw)
    res = celbound.render(scene, analytic_settings(W, H))
    mask = res.passes["object"] >= 0
    expected = 2.0 * focal_px / 10.0  # width 2 at distance 10
    assert abs(mask[H // 2].sum() - expected) <= 1, (mask[H // 2].sum(), expected)
    assert abs(mask[:, W // 2].sum() - expected) <= 1
    # Shift is in units of the fitted dimension.
    fitted = H if fit == "vertical" else W
    scene.set_camera(
        transform=TOP_DOWN, type="perspective", lens=50.0, sensor_fit=fit, shift_x=0.125, **sensor_kw
    )
    shifted = celbound.render(scene, analytic_settings(W, H)).passes["object"] >= 0
    np.testing.assert_allclose(mask_centroid(shifted)[0], W / 2 - 0.125 * fitted, atol=0.5)


def test_orthographic_vertical_fit():
    W, H = 128, 96
    scene = _small_quad_scene(half=1.0)
    scene.set_camera(transform=TOP_DOWN, type="orthographic", ortho_scale=8.0, sensor_fit="vertical")
    mask = celbound.render(scene, analytic_settings(W, H)).passes["object"] >= 0
    assert mask[H // 2].sum() == 2.0 / 8.0 * H  # the 8 units now span the height


def test_perspective_depth_is_along_the_view_axis():
    """A plane facing a perspective camera has one depth everywhere (not the ray length)."""
    scene = ambient_scene()
    pp, pt, _, _ = plane(20.0)
    add_object(scene, pp, pt)
    scene.set_camera(transform=TOP_DOWN, type="perspective", lens=18.0)
    depth = celbound.render(scene, analytic_settings(48, 32)).passes["depth"]
    np.testing.assert_allclose(depth, 10.0, rtol=1e-5)


@pytest.mark.parametrize("camera_type", ["orthographic", "perspective"])
def test_clip_range(camera_type):
    """Geometry nearer than clip_start or farther than clip_end is not seen."""
    scene = ambient_scene()
    near_p, near_t, _, _ = plane(0.5, z=5.0)  # depth 5
    far_p, far_t, _, _ = plane(3.0, z=0.0)  # depth 10
    add_object(scene, near_p, near_t, object_id=1)
    add_object(scene, far_p, far_t, object_id=2)
    W = H = 32

    def seen(clip_start, clip_end):
        scene.set_camera(
            transform=TOP_DOWN,
            type=camera_type,
            ortho_scale=8.0,
            lens=30.0,
            clip_start=clip_start,
            clip_end=clip_end,
        )
        return set(np.unique(celbound.render(scene, analytic_settings(W, H)).passes["object"]).tolist())

    assert seen(0.1, 100.0) == {-1, 1, 2}
    assert seen(6.0, 100.0) == {-1, 2}
    assert seen(0.1, 9.0) == {-1, 1}
    assert seen(6.0, 9.0) == {-1}


def test_render_releases_the_gil():
    """A Python thread keeps running while the core renders (with no callbacks to hand the GIL back)."""
    scene = lit_scene()
    settings = slow_settings(slow_render_size(0.1), threads=1)
    counter = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            counter[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        before = counter[0]
        res = celbound.render(scene, settings)
        during = counter[0] - before
    finally:
        stop.set()
        t.join()
    assert res.stats["time_total"] > 0.03, "test set-up: the render should take a while"
    assert during > 1000, f"the spinning thread advanced only {during} times during the render"


def test_write_png_and_linear_to_srgb(tmp_path):
    Image = pytest.importorskip("PIL.Image")
    x = np.array([0.0, 0.0031308, 0.5, 1.0, 2.0, -1.0], dtype=np.float32)
    srgb = np.asarray(celbound.linear_to_srgb(x))
    np.testing.assert_allclose(srgb, [0.0, 0.04045, 0.7353570, 1.0, 1.0, 0.0], atol=1e-4)
    img = np.zeros((2, 3, 4), np.float32)
    img[0, 0] = (1.0, 0.0, 0.0, 1.0)
    img[1, 2] = (0.5, 0.5, 0.5, 0.5)
    path = tmp_path / "out.png"
    celbound.write_png(path, img)
    back = np.asarray(Image.open(path).convert("RGBA"))
    assert back.shape == (2, 3, 4)
    assert tuple(back[0, 0]) == (255, 0, 0, 255)
    assert tuple(back[1, 2][:3]) == (188, 188, 188)  # sRGB(0.5) = 0.7354 -> 187.5 -> 188
    celbound.write_png(tmp_path / "rgb.png", img[..., :3])
    assert np.asarray(Image.open(tmp_path / "rgb.png")).shape == (2, 3, 3)


def test_write_png_takes_nan_as_zero_and_refuses_empty_images(tmp_path):
    Image = pytest.importorskip("PIL.Image")
    img = np.array([[[np.nan, np.inf, -np.inf, np.nan], [0.5, np.nan, 1.0, 1.0]]], np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "invalid value encountered in cast"
        celbound.write_png(tmp_path / "nan.png", img)
    back = np.asarray(Image.open(tmp_path / "nan.png").convert("RGBA"))
    assert back.tolist() == [[[0, 255, 0, 0], [188, 0, 255, 255]]]
    for shape in ((0, 4, 4), (4, 0, 3)):
        with pytest.raises(ValueError, match="at least one pixel"):
            celbound.write_png(tmp_path / "empty.png", np.zeros(shape, np.float32))
        assert not (tmp_path / "empty.png").exists()


# ---------------------------------------------------------------------------------------------- re-rendering


def _fresh_equivalent(steps):
    scene = lit_scene()
    for step in steps:
        step(scene)
    return scene


def _add_box(scene):
    bp, bt = box(center=(-1.2, 1.0, 0.5), half=0.5)
    scene.add_instance(scene.add_mesh(bp, bt), object_id=3)


def _add_light(scene):
    scene.add_light("spot", position=(1.0, -1.0, 3.0), direction=(-0.2, 0.2, -1.0), energy=400.0)


def _move_camera(scene):
    scene.set_camera(transform=look_at((-4.0, -5.0, 3.0), (0.0, 0.0, 0.5)), type="perspective", lens=30.0)


def _change_world(scene):
    scene.set_world(color=(0.5, 0.4, 0.3), strength=0.6)


def _relight(scene):
    scene.clear_lights()
    scene.add_light("sun", direction=(0.3, -0.5, -1.0), energy=2.5)


@pytest.mark.parametrize(
    "change",
    [_add_box, _add_light, _move_camera, _change_world, _relight],
    ids=["add-instance", "add-light", "move-camera", "change-world", "relight"],
)
def test_changes_between_renders_are_seen(change):
    """A scene rendered, changed and rendered again equals a fresh scene built with the change (nothing
    cached from the first render goes stale)."""
    settings = analytic_settings(
        64, 48, shadows=True, bounces=1, bounce_samples=4, outline=True, quantizer="tau", tau=0.05
    )
    scene = lit_scene()
    first = celbound.render(scene, settings)
    change(scene)
    second = celbound.render(scene, settings)
    _assert_same_result(second, celbound.render(_fresh_equivalent([change]), settings))
    assert not np.array_equal(first.image, second.image), "test set-up: the change should show"


def test_settings_changes_between_renders_are_seen():
    scene = lit_scene()
    s = analytic_settings(64, 48, shadows=True, bounces=1, bounce_samples=4, bands=2)
    celbound.render(scene, s)
    for attr, value in [
        ("bands", 5),
        ("quantizer", "tau"),
        ("shadows", False),
        ("bounces", 0),
        ("outline", True),
    ]:
        setattr(s, attr, value)
        again = celbound.render(scene, s)
        _assert_same_result(again, celbound.render(lit_scene(), s))


def test_seed_only_matters_for_bounces_and_odd_tilings_agree():
    scene = lit_scene()
    base = analytic_settings(40, 30, shadows=True, bounces=0, seed=0)
    other = analytic_settings(40, 30, shadows=True, bounces=0, seed=99)
    _assert_same_result(celbound.render(scene, base), celbound.render(scene, other))
    kw = dict(shadows=True, bounces=1, bounce_samples=4, outline=True)
    ref = celbound.render(scene, analytic_settings(40, 30, tile_size=32, **kw))
    for tile_size, threads in [(1, 2), (7, 3), (4096, 2), (13, 16)]:
        _assert_same_result(
            ref, celbound.render(scene, analytic_settings(40, 30, tile_size=tile_size, threads=threads, **kw))
        )


def test_bounce_samples_zero_gives_no_indirect_light():
    scene = lit_scene()
    zero = celbound.render(
        scene, analytic_settings(40, 30, shadows=True, bounces=1, bounce_samples=0, indirect="path")
    )
    none = celbound.render(scene, analytic_settings(40, 30, shadows=True, bounces=0))
    np.testing.assert_array_equal(zero.passes["band"], none.passes["band"])
    assert np.all(np.isfinite(zero.image))


def test_region_renders_the_same_pixels_as_the_full_frame():
    """A border render (region) gives exactly the full frame's pixels there, bounce samples included."""
    from celbound.demo import build_demo_scene

    scene = build_demo_scene()
    variants = (
        dict(outline=False),
        dict(outline=True, outline_width=3.0),
        dict(outline=False, antialias=3),
        dict(outline=True, outline_width=4.0, antialias=2),
    )
    for variant in variants:
        kw = dict(width=120, height=80, bands=3, bounce_samples=4) | variant
        full = celbound.render(scene, celbound.RenderSettings(**kw))
        part = celbound.render(scene, celbound.RenderSettings(region=(30, 20, 100, 64), **kw))
        assert part.image.shape == (44, 70, 4)
        assert np.array_equal(part.image, full.image[20:64, 30:100])
        # Not the prune pass: how each pixel was decided adapts to the pixels a frame sees (the pass splits
        # a large triangle's cells only where they cover enough of them, docs/pruning.md "Cells").
        for name in ("depth", "band", "object", "outline", "normal"):
            assert np.array_equal(part.passes[name], full.passes[name][20:64, 30:100])
    assert celbound.RenderSettings(region=(1, 2, 3, 4)).region == (1, 2, 3, 4)
    with pytest.raises(ValueError, match="region"):
        celbound.render(scene, celbound.RenderSettings(width=10, height=10, region=(5, 5, 20, 8)))


def test_region_margins_hold_the_depth_edges_slope_rule():
    """The depth edge test reads the pixel beyond a neighbour pair (a step that continues a grazing
    surface's slope draws no line), two pixels from the pixel it marks: a region traces that far around
    itself, or at its margin that pixel is missing and a line appears that the full frame does not have
    (QA: 44 outline pixels in a 4-pixel-wide region of a wall seen edge-on behind a pole)."""
    scene = celbound.Scene()
    wall = np.array([(0, -50, -5), (0, 50, -5), (0, 50, 5), (0, -50, 5)], float)
    scene.add_instance(scene.add_mesh(wall, np.array([(0, 1, 2), (0, 2, 3)])))
    pole = box(center=(0.9, -1.0, 0.0), half=(0.1, 0.1, 3.0))
    scene.add_instance(scene.add_mesh(*pole))
    scene.add_light("sun", direction=(-1, 0.2, -0.5), energy=3.0)
    a = np.radians(25.0)
    forward = np.array([-np.sin(a), np.cos(a), 0.0])
    right = np.cross(forward, (0, 0, 1))
    right /= np.linalg.norm(right)
    camera = np.eye(4)
    camera[:3, 0], camera[:3, 1], camera[:3, 2], camera[:3, 3] = (
        right,
        np.cross(right, forward),
        -forward,
        (3, -6, 0),
    )
    scene.set_camera(camera, lens=35)
    kw = dict(width=96, height=64, threads=1, bounces=0, pruning="off", outline_depth_threshold=0.003)
    kw |= dict(outline_normal=False, outline_object=False, outline_material=False, outline_silhouette=False)
    full = celbound.render(scene, celbound.RenderSettings(**kw))
    assert full.passes["outline"].sum() > 0, "test set-up: the pole's depth edges draw lines"
    for x1 in range(4, 97, 2):
        part = celbound.render(scene, celbound.RenderSettings(region=(x1 - 4, 10, x1, 54), **kw))
        assert np.array_equal(part.passes["outline"], full.passes["outline"][10:54, x1 - 4 : x1]), x1
        assert np.array_equal(part.image, full.image[10:54, x1 - 4 : x1]), x1
