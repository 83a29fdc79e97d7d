"""The bad-input corpus of issue #7 at the core level: every case runs in a fresh Python process, so that a
crash (or a hang: each has a time limit) fails that case alone. Each case either gets a clear error (the
documented exception, naming the argument) or an image that is checked to be correct.

The cases are plain functions below; a child runs one with ``run_case(name)``. tests/core/test_bad_input.py
covers argument checking in-process; this file covers the issue's list of odd scenes end to end:
empty and single-triangle meshes, NaN/inf/huge coordinates, degenerate and duplicate triangles, out-of-range
indices, non-triangle faces, negative scales, zero-length normals, objects at the camera, a camera with no
object, zero or huge resolution, a thousand lights, zero-energy lights, missing textures, 50 material slots,
instances of instances (flattened, as the add-on exports them) and a render cancelled at every stage.
"""

from __future__ import annotations

import math
import time

import celbound
import numpy as np
import pytest

from .robust_support import describe_exit, run_child
from .scenes import TOP_DOWN, add_object, box, look_at, rect, rotate, scale, translate, uv_sphere

CASES = {}


def case(fn):
    CASES[fn.__name__] = fn
    return fn


def run_case(name: str) -> None:
    """Entry point of the child process."""
    CASES[name]()
    print(f"CASE-OK {name}")


# ---------------------------------------------------------------------------------------------- helpers

WORLD = (0.2, 0.3, 0.4)
W = H = 32  # an orthographic top-down view of [-2, 2]^2: pixel centres at odd multiples of 1/16
QUAD_P, QUAD_T, QUAD_N, QUAD_UV = rect((-1.0, -1.0, 0.0), (2.0, 0.0, 0.0), (0.0, 2.0, 0.0))


def base_scene(world=WORLD, strength=1.0, sun=True) -> celbound.Scene:
    scene = celbound.Scene()
    scene.set_world(color=world, strength=strength)
    scene.set_camera(
        transform=TOP_DOWN, type="orthographic", ortho_scale=4.0, clip_start=0.01, clip_end=100.0
    )
    if sun:
        scene.add_light("sun", direction=(0.3, -0.2, -1.0), energy=3.0)
    return scene


def settings(w=W, h=H, **kw) -> celbound.RenderSettings:
    args = dict(width=w, height=h, bands=3, shadows=True, bounces=0, outline=False, threads=2)
    args.update(kw)
    return celbound.RenderSettings(**args)


def render(scene, w=W, h=H, **kw):
    return celbound.render(scene, settings(w, h, **kw))


def quad_scene(**kw):
    scene = base_scene(**kw)
    add_object(scene, QUAD_P, QUAD_T)
    return scene


def pixel_centres(w=W, h=H, ortho_scale=4.0):
    """World (x, y) of the pixel centres of the top-down view: arrays of shape (h, w)."""
    pix = ortho_scale / max(w, h)
    xs = (np.arange(w) + 0.5 - w / 2) * pix
    ys = (h / 2 - (np.arange(h) + 0.5)) * pix
    return np.meshgrid(xs, ys)


def quad_mask():
    x, y = pixel_centres()
    return (np.abs(x) < 1) & (np.abs(y) < 1)


def assert_background_only(res, world=WORLD, strength=1.0):
    assert np.all(res.passes["object"] == -1), "nothing should be hit"
    assert np.all(res.passes["band"] == -1)
    assert np.all(np.isposinf(res.passes["depth"]))
    expected = np.broadcast_to([*(np.float32(c) * np.float32(strength) for c in world), 1.0], res.image.shape)
    np.testing.assert_allclose(res.image, expected, rtol=0, atol=1e-7)


def assert_valid(res, w=W, h=H):
    """What every image must satisfy: shapes, finiteness, consistent passes."""
    assert res.image.shape == (h, w, 4) and res.image.dtype == np.float32
    assert np.all(np.isfinite(res.image)), "non-finite pixels"
    hit = res.passes["object"] >= 0
    assert np.array_equal(hit, res.passes["band"] >= 0), "band and object passes disagree"
    assert np.all(np.isfinite(res.passes["depth"][hit])) and np.all(np.isposinf(res.passes["depth"][~hit]))
    n = res.passes["normal"][hit]
    assert np.all(np.isfinite(n)), "non-finite normals"
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-4)
    assert np.all(res.passes["normal"][~hit] == 0)


def assert_same_image(a, b, what=""):
    np.testing.assert_array_equal(a.image, b.image, err_msg=what)
    np.testing.assert_array_equal(a.passes["band"], b.passes["band"], err_msg=what)
    np.testing.assert_array_equal(a.passes["object"], b.passes["object"], err_msg=what)


def expect_value_error(fn, *names):
    try:
        fn()
    except ValueError as e:
        msg = str(e)
        assert any(n in msg for n in names), f"message {msg!r} should name one of {names}"
        return msg
    raise AssertionError(f"expected a ValueError naming one of {names}")


def refused_or(fn, names, check):
    """Either a ValueError naming one of `names`, or a result that passes `check`."""
    try:
        res = fn()
    except ValueError as e:
        assert any(n in str(e) for n in names), f"message {str(e)!r} should name one of {names}"
        return None
    check(res)
    return res


# ---------------------------------------------------------------------------------------------- meshes


@case
def empty_mesh():
    scene = base_scene()

    def build():
        add_object(scene, np.zeros((0, 3)), np.zeros((0, 3), np.int32))
        return render(scene)

    refused_or(build, ("positions", "triangles"), assert_background_only)


@case
def mesh_with_vertices_but_no_triangles():
    scene = base_scene()

    def build():
        add_object(scene, QUAD_P, np.zeros((0, 3), np.int64), normals=QUAD_N, uvs=QUAD_UV)
        return render(scene, outline=True, bounces=1)

    refused_or(build, ("triangles",), assert_background_only)


@case
def single_triangle():
    """Coverage equals the analytic inside test at every pixel centre (no centre lies on an edge)."""
    scene = base_scene()
    p = np.array([[-1.0, -1.0, 0.0], [1.03, -1.0, 0.0], [-1.0, 1.03, 0.0]])
    _, inst = add_object(scene, p, [[0, 1, 2]])
    res = render(scene)
    assert_valid(res)
    x, y = pixel_centres()
    inside = (x > -1) & (y > -1) & (x + y < 0.03)
    np.testing.assert_array_equal(res.passes["object"] >= 0, inside)
    assert np.all(res.passes["object"][inside] == inst)
    assert len(np.unique(res.passes["band"][inside])) == 1, "a flat triangle under a sun is one band"
    assert res.stats["triangles"] == 1 and res.stats["triangles_degenerate"] == 0


@case
def nan_and_inf_coordinates():
    for bad in (np.nan, np.inf, -np.inf):
        for arg in ("positions", "normals", "uvs"):
            arrays = dict(positions=QUAD_P.copy(), normals=QUAD_N.copy(), uvs=QUAD_UV.copy())
            arrays[arg][2, 1] = bad
            scene = base_scene()

            def build(scene=scene, arrays=arrays):
                add_object(scene, arrays["positions"], QUAD_T, normals=arrays["normals"], uvs=arrays["uvs"])
                render(scene)

            expect_value_error(build, arg)


@case
def coordinates_beyond_float32():
    """1e39 is finite in float64 but not in float32, the core's precision: refused, naming positions."""
    p = QUAD_P.copy()
    p[0, 0] = 1e39
    scene = base_scene()
    expect_value_error(lambda: add_object(scene, p, QUAD_T), "positions")


@case
def huge_triangle_whose_area_overflows():
    """A triangle 1e30 across: its cross product overflows float32, so it is skipped and counted as
    degenerate; the image is the quad's alone."""
    ref = render(quad_scene())
    scene = quad_scene()
    add_object(
        scene, [[-1e30, -1e30, -2.0], [1e30, -1e30, -2.0], [0.0, 1e30, -2.0]], [[0, 1, 2]], object_id=10
    )
    res = render(scene)
    assert_valid(res)
    assert res.stats["triangles_degenerate"] == 1
    assert_same_image(res, ref)


@case
def huge_finite_floor():
    """A floor 1e15 across (area finite in float32) under the quad: it fills the rest of the view at depth
    11, facing up, lit by the sun exactly like a floor 10 across."""

    def scene_with_floor(half):
        scene = quad_scene()
        add_object(
            scene, [[-half, -half, -1.0], [half, -half, -1.0], [0.0, half, -1.0]], [[0, 1, 2]], object_id=9
        )
        return scene

    ref = render(scene_with_floor(10.0))
    res = render(scene_with_floor(1e15))
    obj = res.passes["object"]
    mask = quad_mask()
    assert np.all(obj[mask] == 0), "the quad stays on top"
    assert np.all(obj[~mask] == 9), "the huge floor fills the rest"
    np.testing.assert_allclose(res.passes["depth"][~mask], 11.0, rtol=1e-5)
    np.testing.assert_allclose(
        res.passes["normal"][~mask],
        np.broadcast_to((0, 0, 1), (int((~mask).sum()), 3)),
        atol=1e-6,
        err_msg="the huge floor's normals",
    )
    assert_same_image(res, ref, "a floor 1e15 across should look like one 10 across")
    assert_valid(res)


@case
def huge_instance_scale():
    """A scale of 1e20 overflows the float determinant: refused naming the transform, or rendered as a
    plane covering the view."""
    scene = base_scene()
    mesh = scene.add_mesh(QUAD_P, QUAD_T)

    def build():
        scene.add_instance(mesh, transform=scale((1e20, 1e20, 1.0)))
        return render(scene)

    def covers(res):
        assert_valid(res)
        assert np.all(res.passes["object"] == 0)

    refused_or(build, ("transform",), covers)


@case
def degenerate_triangles():
    """Zero-area triangles (a repeated index, collinear points, one point, a 1e-30 sliver) are skipped and
    counted; the image is the quad's alone."""
    ref = render(quad_scene())
    p = np.vstack([QUAD_P, [[5.0, 5.0, 0.0], [6.0, 6.0, 0.0], [7.0, 7.0, 0.0], [0.5, 0.5, 1e-30]]])
    t = np.vstack([QUAD_T, [[0, 0, 1], [4, 5, 6], [2, 2, 2], [7, 7, 4]]])
    scene = base_scene()
    add_object(scene, p, t)
    res = render(scene)
    assert_valid(res)
    assert res.stats["triangles_degenerate"] == 4
    assert_same_image(res, ref)


@case
def duplicate_triangles():
    """Each triangle twice, once with the winding reversed: the same image as one copy."""
    ref = render(quad_scene(), outline=True)
    scene = base_scene()
    add_object(scene, QUAD_P, np.vstack([QUAD_T, QUAD_T, QUAD_T[:, ::-1]]))
    res = render(scene, outline=True)
    assert_valid(res)
    assert_same_image(res, ref)
    np.testing.assert_allclose(res.passes["depth"], ref.passes["depth"], rtol=1e-6)


@case
def tiny_denormal_triangles():
    """Triangles of denormal size: skipped as degenerate or hit, but never a crash or a NaN."""
    scene = quad_scene()
    d = 1e-41
    p = np.array([[0, 0, 0.5], [d, 0, 0.5], [0, d, 0.5], [d, d, 0.5], [0.5, 0.5, 0.5]], np.float32)
    add_object(scene, p, [[0, 1, 2], [1, 3, 2], [0, 1, 4]])
    res = render(scene, bounces=1, bounce_samples=2)
    assert_valid(res)


@case
def out_of_range_indices():
    for t in ([[0, 1, 4]], [[0, 1, 2], [0, 2, 10**9]], [[0, 1, 2**32]]):
        scene = base_scene()
        expect_value_error(
            lambda t=t, scene=scene: add_object(scene, QUAD_P, np.array(t, np.int64)), "triangles"
        )


@case
def negative_indices():
    for t in ([[0, 1, -1]], [[-(2**31), 1, 2]]):
        scene = base_scene()
        expect_value_error(
            lambda t=t, scene=scene: add_object(scene, QUAD_P, np.array(t, np.int64)), "triangles"
        )


@case
def non_triangle_faces():
    """Quads or n-gons must be triangulated first: an (M, 4) array is refused, naming triangles."""
    scene = base_scene()
    expect_value_error(lambda: add_object(scene, QUAD_P, np.array([[0, 1, 2, 3]])), "triangles")
    expect_value_error(lambda: add_object(scene, QUAD_P, np.array([0, 1, 2, 3])), "triangles")
    expect_value_error(lambda: add_object(scene, QUAD_P, np.array([[0, 1]])), "triangles")


@case
def negative_scales_mirror_normals():
    """Mirrored instances of a sphere (one axis, three axes) are still spheres: same bands and outward
    normals as the unmirrored one (a wrong normal transform would light the far side)."""
    sp, st, sn = uv_sphere(1.2, n_lon=48, n_lat=24)
    ref_scene = base_scene()
    add_object(ref_scene, sp, st, normals=sn)
    ref = render(ref_scene, 64, 64)
    for s in ((-1, 1, 1), (1, -1, 1), (-1, -1, -1), (1, 1, -1)):
        scene = base_scene()
        add_object(scene, sp, st, normals=sn, transform=scale(s))
        res = render(scene, 64, 64)
        assert_valid(res, 64, 64)
        hit = ref.passes["object"] >= 0
        assert np.array_equal(res.passes["object"] >= 0, hit), f"scale {s}: coverage differs"
        differ = (res.passes["band"] != ref.passes["band"]).mean()
        assert differ < 0.01, f"scale {s}: {differ:.1%} of pixels change band"
        dots = np.einsum("ij,ij->i", res.passes["normal"][hit], ref.passes["normal"][hit])
        assert np.quantile(dots, 0.99) > 0.999 and dots.min() > 0.9, f"scale {s}: normals differ"


@case
def negative_scale_flat_quad():
    ref = render(quad_scene())
    for s in ((-1, 1, 1), (1, 1, -1), (-1, -1, -1)):
        scene = base_scene()
        add_object(scene, QUAD_P, QUAD_T, transform=scale(s))
        res = render(scene)
        assert_valid(res)
        assert_same_image(res, ref, f"scale {s}")
        assert np.all(res.passes["normal"][quad_mask()][:, 2] > 0.999), "normals face the camera"


@case
def zero_length_normals():
    """All-zero vertex normals fall back to the face normal: the same image as no normals at all."""
    ref_scene = base_scene()
    sp, st, _ = uv_sphere(1.2, n_lon=24, n_lat=12)
    add_object(ref_scene, sp, st)
    ref = render(ref_scene)
    scene = base_scene()
    add_object(scene, sp, st, normals=np.zeros_like(sp))
    res = render(scene)
    assert_valid(res)
    assert_same_image(res, ref)


@case
def cancelling_and_partly_zero_normals():
    """Vertex normals that are zero on some vertices and opposite on others (they cancel when
    interpolated): finite unit normals everywhere, along ±z as interpolated (a normal that points behind
    the face is kept, as Cycles keeps it), and some on each side."""
    n = np.array([[0, 0, 1], [0, 0, -1], [0, 0, 0], [0, 0, 1]], float)
    scene = base_scene()
    add_object(scene, QUAD_P, QUAD_T, normals=n)
    res = render(scene, bounces=1, bounce_samples=2)
    assert_valid(res)
    z = res.passes["normal"][quad_mask()][:, 2]
    assert np.all(np.abs(z) > 0.999) and np.any(z > 0.999) and np.any(z < -0.999)


# ---------------------------------------------------------------------------------------------- camera


@case
def camera_inside_an_object():
    """A perspective camera inside a closed box: every pixel sees the inside, at a positive depth."""
    scene = base_scene(sun=False)
    bp, bt = box(half=3.0)
    _, inst = add_object(scene, bp, bt)
    scene.add_light("point", position=(0.5, 0.5, 0.5), energy=300.0)
    scene.set_camera(transform=look_at((0.0, 0.0, 0.0), (1.0, 0.3, 0.2)), type="perspective", lens=18.0)
    res = render(scene, shadows=True, bounces=1, bounce_samples=2, outline=True)
    assert_valid(res)
    assert np.all(res.passes["object"] == inst)
    assert np.all(res.passes["depth"] > 0)


@case
def object_at_the_camera():
    """A quad through the camera's eye (nearer than clip_start), and one edge-on through it: neither may
    break the render; what lies beyond is seen as without them."""
    cam = translate((0.0, 0.0, 10.0))

    def scene_with(extra):
        scene = base_scene()
        scene.set_camera(transform=cam, type="perspective", lens=30.0, clip_start=0.1)
        add_object(scene, QUAD_P, QUAD_T)
        if extra:
            p, t, _, _ = rect((-0.5, -0.5, 10.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))  # through the eye
            add_object(scene, p, t)
            p, t, _, _ = rect((0.0, -3.0, 7.0), (0.0, 6.0, 0.0), (0.0, 0.0, 6.0))  # edge-on, through the eye
            add_object(scene, p, t)
        return scene

    ref = render(scene_with(False))
    res = render(scene_with(True))
    assert_valid(res)
    hit_extra = res.passes["object"] >= 1
    # The edge-on quad is exactly along the central pixel column at most; elsewhere the image is the same.
    assert hit_extra.sum() <= H, f"{hit_extra.sum()} pixels see the edge-on or clipped quads"
    same = ~hit_extra
    np.testing.assert_array_equal(res.image[same], ref.image[same])


@case
def camera_transform_scale_is_ignored():
    """docs: the camera's scale is ignored. Scaled camera matrices, uniform or not, small or huge, give the
    unscaled camera's image, or a ValueError naming the transform (a scale too small to invert)."""
    ref = render(quad_scene())
    for s in ((1e-3, 1e-3, 1e-3), (2.0, 0.5, 3.0), (1e3, 1e3, 1e3), (1e20, 1e20, 1e20), (1.0, 1e25, 1.0)):
        scene = quad_scene()
        cam = TOP_DOWN @ scale(s)

        def build(scene=scene, cam=cam):
            scene.set_camera(
                transform=cam, type="orthographic", ortho_scale=4.0, clip_start=0.01, clip_end=100.0
            )
            return render(scene)

        def same(res, s=s):
            assert_valid(res)
            assert_same_image(res, ref, f"camera scale {s}")

        refused_or(build, ("transform",), same)


@case
def camera_with_no_object():
    scene = base_scene()
    scene.add_light("point", position=(0.0, 0.0, 2.0), energy=100.0)
    scene.add_mesh(QUAD_P, QUAD_T)  # a mesh with no instance is data, not in the world
    res = render(scene, outline=True, bounces=1)
    assert_background_only(res)


@case
def no_camera_set_uses_the_default():
    """Scene defaults: the camera at the origin looking down -Z; a quad at z = -5 is seen in the middle."""
    scene = celbound.Scene()
    add_object(scene, QUAD_P + [0.0, 0.0, -5.0], QUAD_T)
    res = celbound.render(scene, celbound.RenderSettings(width=16, height=16))
    assert_valid(res, 16, 16)
    assert res.passes["object"][8, 8] == 0 and res.passes["object"][0, 0] == -1


# ---------------------------------------------------------------------------------------------- resolution


@case
def zero_and_negative_resolution():
    scene = quad_scene()
    for kw, name in (
        (dict(width=0), "width"),
        (dict(height=0), "height"),
        (dict(width=-1), "width"),
        (dict(height=-7), "height"),
    ):
        expect_value_error(
            lambda kw=kw: celbound.render(scene, celbound.RenderSettings(**{"width": 8, "height": 8, **kw})),
            name,
        )
    assert_valid(render(scene))  # the scene is fine afterwards


@case
def huge_resolution():
    """Beyond memory: MemoryError saying how much, quickly; beyond the size limit: ValueError."""
    scene = quad_scene()
    t0 = time.perf_counter()
    try:
        celbound.render(scene, celbound.RenderSettings(width=65536, height=65536))
    except MemoryError as e:
        assert "MiB" in str(e), e
    else:
        raise AssertionError("a 65536 x 65536 render (hundreds of GiB) should raise MemoryError")
    assert time.perf_counter() - t0 < 5.0
    for kw in (dict(width=65537, height=4), dict(width=4, height=10**6)):
        expect_value_error(
            lambda kw=kw: celbound.render(scene, celbound.RenderSettings(**kw)), "width", "height"
        )
    assert_valid(render(scene))


@case
def one_pixel_and_one_row_images():
    scene = quad_scene()
    for w, h in ((1, 1), (1, 40), (40, 1), (3, 2)):
        res = celbound.render(
            scene, settings(w, h, outline=True, outline_width=3.0, bounces=1, bounce_samples=2)
        )
        assert_valid(res, w, h)
    assert celbound.render(scene, settings(1, 1)).passes["object"][0, 0] == 0


# ---------------------------------------------------------------------------------------------- lights


@case
def a_thousand_sun_lights():
    """1000 suns of strength π/1000 light the quad like one sun of strength π; shadows on, and exact
    pruning still bit-identical to pruning off."""
    one = base_scene(sun=False)
    add_object(one, QUAD_P, QUAD_T)
    one.add_light("sun", direction=(0.0, 0.0, -1.0), energy=math.pi)
    ref = render(one, bands=4)
    scene = base_scene(sun=False)
    add_object(scene, QUAD_P, QUAD_T)
    for _ in range(1000):
        scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=math.pi / 1000)
    assert scene.light_count == 1000
    res = render(scene, bands=4)
    assert_valid(res)
    np.testing.assert_array_equal(res.passes["band"], ref.passes["band"])
    assert_same_image(res, render(scene, bands=4, pruning="off"), "exact vs off")


@case
def a_thousand_point_lights():
    rng = np.random.default_rng(7)
    scene = base_scene(sun=False)
    sp, st, sn = uv_sphere(0.8, center=(0.0, 0.0, 0.8), n_lon=24, n_lat=12)
    add_object(scene, QUAD_P * 1.5, QUAD_T)
    add_object(scene, sp, st, normals=sn)
    for p in rng.uniform((-3, -3, 0.5), (3, 3, 4), (1000, 3)):
        scene.add_light("point", position=p, energy=float(rng.uniform(0.5, 5.0)), radius=0.05)
    t0 = time.perf_counter()
    res = render(scene, 48, 48, bounces=1, bounce_samples=2)
    # A guard against a hang, not a speed test: the irradiance cache's 16k probes gather all 1,000 lights
    # with shadow rays at every ray hit (some 300 M rays, 45-50 s on the 2-core development machine).
    assert time.perf_counter() - t0 < 150.0
    assert_valid(res, 48, 48)
    assert_same_image(res, render(scene, 48, 48, bounces=1, bounce_samples=2, pruning="off"), "exact vs off")


@case
def zero_energy_lights():
    """Lights of every type with zero energy add nothing: the image of the same scene without lights."""
    ref = render(quad_scene(sun=False), bounces=1, bounce_samples=2)
    scene = quad_scene(sun=False)
    scene.add_light("sun", energy=0.0)
    scene.add_light("point", position=(0, 0, 2), energy=0.0)
    scene.add_light("spot", position=(0, 0, 2), direction=(0, 0, -1), energy=0.0)
    scene.add_light("area", position=(0, 0, 2), direction=(0, 0, -1), energy=0.0, size=0.0)
    res = render(scene, bounces=1, bounce_samples=2)
    assert_valid(res)
    assert_same_image(res, ref)


@case
def lights_on_and_inside_geometry():
    """A point light exactly on the quad, a spot at its corner, an area light of zero size inside a box."""
    scene = quad_scene(sun=False)
    bp, bt = box(center=(0.0, 0.0, 0.5), half=0.3)
    add_object(scene, bp, bt)
    scene.add_light("point", position=(0.5, 0.5, 0.0), energy=100.0)
    scene.add_light("spot", position=(1.0, 1.0, 0.0), direction=(-1, -1, 0), energy=100.0)
    scene.add_light("area", position=(0.0, 0.0, 0.5), direction=(0, 0, 1), energy=100.0, size=0.0)
    res = render(scene, bounces=1, bounce_samples=4)
    assert_valid(res)


# ---------------------------------------------------------------------------------------------- materials


def _strips(n_slots, scene):
    """n thin quads side by side, quad i with material slot i, and n materials of distinct colours; lit
    by the world alone at L = 1.5, so every surface shows exactly its base colour."""
    colours = [
        ((i * 37 % 256) / 255.0, (i * 91 % 256) / 255.0, ((i * 53 + 17) % 256) / 255.0)
        for i in range(n_slots)
    ]
    for c in colours:
        scene.add_material(base_color=c)
    ps, ts = [], []
    for i in range(n_slots):
        p, t, _, _ = rect((-2.0 + 4.0 * i / n_slots, -0.5, 0.0), (4.0 / n_slots, 0.0, 0.0), (0.0, 1.0, 0.0))
        ps.append(p)
        ts.append(t + 4 * i)
    slots = np.repeat(np.arange(n_slots), 2)
    add_object(scene, np.vstack(ps), np.vstack(ts), material_indices=slots)
    return colours


def _check_strips(n_slots):
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.5)
    scene.set_camera(transform=TOP_DOWN, type="orthographic", ortho_scale=4.0)
    colours = _strips(n_slots, scene)
    w = 4 * n_slots  # four pixels per strip
    res = celbound.render(scene, settings(w, 8, outline=False, shadows=False))
    assert_valid(res, w, 8)
    for i, c in enumerate(colours):
        np.testing.assert_allclose(
            res.image[4, 4 * i + 1 : 4 * i + 3, :3], [c, c], atol=1e-6, err_msg=f"slot {i}"
        )
    assert_same_image(
        res, celbound.render(scene, settings(w, 8, outline=False, pruning="off")), "exact vs off"
    )


@case
def fifty_material_slots():
    _check_strips(50)


@case
def seventy_material_slots():
    """More slots than a 64-bit slot mask holds (the pruning hierarchy's): still every colour right."""
    _check_strips(70)


@case
def material_map_beyond_scene_materials():
    """An instance mapping slots to scene materials that do not exist: the default grey, not a crash."""
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.5)
    scene.set_camera(transform=TOP_DOWN, type="orthographic", ortho_scale=4.0)
    scene.add_material(base_color=(1.0, 0.0, 0.0))
    add_object(scene, QUAD_P, QUAD_T, material_indices=[0, 1], materials=[7, 10**6])
    res = render(scene, shadows=False)
    assert_valid(res)
    colours = np.unique(res.image[quad_mask()][:, :3].round(6), axis=0)
    assert len(colours) == 1 and colours[0][0] == colours[0][1] == colours[0][2], colours


@case
def missing_and_bad_textures():
    """No texture: the base colour. A textured material on a mesh without uvs: the texture at uv (0, 0).
    Empty, flat or NaN textures: refused naming texture."""
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.5)
    scene.set_camera(transform=TOP_DOWN, type="orthographic", ortho_scale=4.0)
    plain = scene.add_material(base_color=(0.5, 0.25, 1.0))
    tex = np.zeros((2, 2, 4), np.float32)
    tex[1, 0] = (0.0, 1.0, 0.0, 1.0)  # bottom-left texel (top row first): uv (0, 0)
    textured = scene.add_material(base_color=(1.0, 1.0, 1.0), texture=tex)
    add_object(scene, QUAD_P, QUAD_T, uvs=QUAD_UV, materials=[plain])
    add_object(scene, QUAD_P + [0.0, 0.0, 1.0], QUAD_T[:1], materials=[textured])  # no uvs
    res = render(scene, shadows=False)
    assert_valid(res)
    obj = res.passes["object"]
    np.testing.assert_allclose(
        res.image[obj == 0][:, :3], np.broadcast_to((0.5, 0.25, 1.0), (int((obj == 0).sum()), 3))
    )
    # uv (0, 0) is the corner the four texels share under repeat wrapping: bilinear gives their mean.
    np.testing.assert_allclose(
        res.image[obj == 1][:, :3], np.broadcast_to((0.0, 0.25, 0.0), (int((obj == 1).sum()), 3))
    )
    for bad in (np.zeros((0, 4, 4)), np.zeros((4, 0, 4)), np.zeros((4, 4)), np.full((2, 2, 4), np.nan)):
        expect_value_error(lambda bad=bad: scene.add_material(texture=bad), "texture")


@case
def huge_material_slot_index():
    scene = base_scene()
    expect_value_error(
        lambda: add_object(scene, QUAD_P, QUAD_T, material_indices=[0, 2**40]), "material_indices"
    )
    expect_value_error(
        lambda: add_object(scene, QUAD_P, QUAD_T, material_indices=[0, -1]), "material_indices"
    )


# ---------------------------------------------------------------------------------------------- instancing


def _bake(positions, m):
    return positions @ m[:3, :3].T + m[:3, 3]


@case
def instances_of_instances_flattened():
    """A collection (sphere, box, quad) instanced 3 times in a collection instanced 3 times in another:
    9 copies of each object (27 instances) with composed transforms, as the add-on exports nested collection instances.
    It must look like the same geometry baked into world space (up to float rounding at edges)."""
    sp, st, _ = uv_sphere(0.3, n_lon=16, n_lat=8)
    bp, bt = box(half=0.2)
    objects = [
        (sp, st, translate((0.0, 0.0, 0.3))),
        (bp, bt, translate((0.6, 0.0, 0.2))),
        (QUAD_P * 0.3, QUAD_T, translate((0.0, 0.6, 0.01))),
    ]
    level1 = [translate((x, 0.0, 0.0)) @ rotate("z", 0.3 * x) for x in (-1.2, 0.0, 1.2)]
    level2 = [translate((0.0, y, 0.0)) @ scale((0.9, 0.9, 0.9)) for y in (-1.3, 0.0, 1.3)]
    inst_scene, baked_scene = base_scene(), base_scene()
    meshes = [inst_scene.add_mesh(p, t) for p, t, _ in objects]
    k = 0
    for outer in level2:
        for inner in level1:
            for mesh, (p, t, local) in zip(meshes, objects):
                m = outer @ inner @ local
                inst_scene.add_instance(mesh, transform=m, object_id=k)
                add_object(baked_scene, _bake(p, m), t, object_id=k)
                k += 1
    assert inst_scene.instance_count == 27 and inst_scene.mesh_count == 3
    a, b = render(inst_scene, 96, 96), render(baked_scene, 96, 96)
    assert_valid(a, 96, 96)
    assert a.stats["triangles_instanced"] == b.stats["triangles"]
    assert (a.passes["object"] != b.passes["object"]).mean() < 0.01
    assert (a.passes["band"] != b.passes["band"]).mean() < 0.02
    assert len(np.unique(a.passes["object"])) > 20, "most of the 27 copies are visible"


@case
def deeply_nested_instance_chain():
    """Twenty levels of instancing flattened to one composed transform per level; each level's copy is
    where its baked twin is."""
    bp, bt = box(half=0.08)
    inst_scene, baked_scene = base_scene(), base_scene()
    mesh = inst_scene.add_mesh(bp, bt)
    m = translate((-1.7, -1.0, 0.0))
    step = translate((0.2, 0.0, 0.02)) @ rotate("z", 0.07) @ scale((0.99, 1.01, 0.99))
    for level in range(20):
        m = m @ step
        inst_scene.add_instance(mesh, transform=m, object_id=level)
        add_object(baked_scene, _bake(bp, m), bt, object_id=level)
    a, b = render(inst_scene, 96, 96), render(baked_scene, 96, 96)
    assert_valid(a, 96, 96)
    assert (a.passes["object"] != b.passes["object"]).mean() < 0.01
    assert len(np.unique(a.passes["object"])) == 21  # 20 copies and the background


@case
def near_singular_instance_transform():
    """An instance whose transform squashes one axis to ~1e-38 (not singular: its determinant is not 0):
    refused naming the transform, or rendered with unit normals and exact pruning bit-identical to
    pruning off. (Found by the fuzzer: native/fuzz/crashes/exact-pruning-near-singular-instance.)"""
    m = np.array(
        [
            [1.47756974e-38, 0.778836668, 0, 0.4],
            [6.24706422e-39, -1.84212196, 0, 0.1],
            [0, 0, -1.98333335, 0],
            [0, 0, 0, 1],
        ]
    )
    scene = celbound.Scene()
    scene.set_world(color=(0.1, 0.1, 0.12), strength=1.0)
    scene.add_light("sun", direction=(0.3, -0.2, -1.0), energy=3.0)
    mesh = scene.add_mesh([[1, 0, 1], [1, 1, -2], [-1.98333335, 0, 0]], [[0, 1, 2]])

    def build():
        scene.add_instance(mesh, transform=m)
        return celbound.render(scene, settings(16, 16, bands=2, shadows=False))

    def exact(res):
        assert_valid(res, 16, 16)
        assert_same_image(
            res,
            celbound.render(scene, settings(16, 16, bands=2, shadows=False, pruning="off")),
            "exact vs off",
        )

    refused_or(build, ("transform",), exact)


@case
def bad_instance_transforms():
    scene = base_scene()
    mesh = scene.add_mesh(QUAD_P, QUAD_T)
    bad = [np.full((4, 4), np.nan), scale((1.0, 0.0, 1.0)), np.zeros((4, 4)), np.eye(3)]
    inf = np.eye(4)
    inf[0, 3] = np.inf
    for m in bad + [inf]:
        expect_value_error(lambda m=m: scene.add_instance(mesh, transform=m), "transform")
    assert_background_only(render(scene))


# ---------------------------------------------------------------------------------------------- cancel


def _cancel_scene():
    scene = quad_scene()
    sp, st, sn = uv_sphere(0.6, center=(0.3, 0.2, 0.6), n_lon=32, n_lat=16)
    add_object(scene, sp, st, normals=sn)
    return scene


CANCEL_SETTINGS = dict(bounces=1, bounce_samples=4, outline=True, outline_width=2.0, threads=2, tile_size=8)


def _render_cancelling_after(scene, n):
    """Renders with cancel() returning True once progress was called more than n times. Returns
    (result or None if cancelled, the progress fraction at the cancel, number of progress calls)."""
    fractions = []

    def progress(f):
        fractions.append(f)

    try:
        res = celbound.render(
            scene, settings(64, 64, **CANCEL_SETTINGS), progress=progress, cancel=lambda: len(fractions) > n
        )
    except celbound.CancelledError:
        return None, fractions[-1] if fractions else None, len(fractions)
    return res, None, len(fractions)


def _cancel_after(n):
    ref = celbound.render(_cancel_scene(), settings(64, 64, **CANCEL_SETTINGS))
    scene = _cancel_scene()
    res, at, _ = _render_cancelling_after(scene, n)
    if res is not None:  # the cancel came after the work was done: the finished image is kept
        assert_same_image(res, ref)
    # Cancelled or not, the scene renders as a fresh one afterwards.
    assert_same_image(celbound.render(scene, settings(64, 64, **CANCEL_SETTINGS)), ref, f"after cancel {n}")
    return res, at


def _make_cancel_case(n):
    def fn():
        res, at = _cancel_after(n)
        if n < 4:  # each stage asks once before it starts (0, 0.2, 0.95, 0.975): call n+1 cancels stage n
            assert res is None, f"cancel after {n} progress calls should cancel"
            assert at is not None

    fn.__name__ = f"cancel_after_{n}_progress_calls"
    CASES[fn.__name__] = fn


for _n in range(6):
    _make_cancel_case(_n)


@case
def cancel_at_every_stage():
    """N = 0, 1, 2, ... until a render completes: every N gives CancelledError or the full image, the
    cancels land in every stage (visibility, shading, outline edges, outline widening), and the scene
    stays usable throughout."""
    ref = celbound.render(_cancel_scene(), settings(64, 64, **CANCEL_SETTINGS))
    scene = _cancel_scene()
    stages = set()
    for n in range(10000):
        res, at, _ = _render_cancelling_after(scene, n)
        if res is not None:
            assert_same_image(res, ref, f"completed after {n}")
            break
        stages.add(0 if at < 0.2 else 1 if at < 0.95 else 2 if at < 0.975 else 3)
        assert_same_image(
            celbound.render(scene, settings(64, 64, **CANCEL_SETTINGS)), ref, f"after cancel {n}"
        )
    else:
        raise AssertionError("never completed")
    assert stages == {0, 1, 2, 3}, f"cancelled in stages {sorted(stages)} only"


# ---------------------------------------------------------------------------------------------- the tests


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_case_in_a_fresh_process(name):
    proc = run_child(
        f"""
        from core.test_bad_input_corpus import run_case
        run_case({name!r})
        """,
        timeout=180,
    )
    assert proc.returncode == 0 and f"CASE-OK {name}" in proc.stdout, describe_exit(proc)


def test_corpus_has_at_least_30_cases():
    assert len(CASES) >= 30, len(CASES)
