"""Bad input raises the documented exception (ValueError naming the argument, MemoryError) or renders
correctly; it never crashes (docs/python-api.md "Errors")."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import celbound
import numpy as np
import pytest

from .scenes import TOP_DOWN, add_object, analytic_settings, rect, set_ortho_camera, uv_sphere

QUAD_P, QUAD_T, QUAD_N, QUAD_UV = rect((-1.0, -1.0, 0.0), (2.0, 0.0, 0.0), (0.0, 2.0, 0.0))


def world_scene():
    scene = celbound.Scene()
    scene.set_world(color=(0.2, 0.3, 0.4), strength=1.0)
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    return scene


def render_small(scene, **kw):
    return celbound.render(scene, analytic_settings(32, 32, **kw))


def assert_value_error(excinfo, *names):
    message = str(excinfo.value)
    assert any(n in message for n in names), f"message {message!r} should name one of {names}"


def build_and_render(positions=QUAD_P, triangles=QUAD_T, **mesh_kwargs):
    scene = world_scene()
    add_object(scene, positions, triangles, **mesh_kwargs)
    return render_small(scene)


def reference_quad_render():
    return build_and_render()


# ---------------------------------------------------------------------------------------------- mesh arrays


@pytest.mark.parametrize(
    "arg, kwargs",
    [
        ("positions", dict(positions=np.zeros((4, 2)))),
        ("positions", dict(positions=np.zeros((4, 3, 1)))),
        ("positions", dict(positions=np.zeros(12))),
        ("triangles", dict(triangles=np.array([[0, 1, 2, 3]]))),
        ("triangles", dict(triangles=np.array([0, 1, 2]))),
        ("normals", dict(normals=np.zeros((3, 3)) + [0, 0, 1])),  # one per vertex: 4 needed
        ("normals", dict(normals=np.zeros((4, 2)))),
        ("uvs", dict(uvs=np.zeros((4, 3)))),
        ("uvs", dict(uvs=np.zeros((5, 2)))),
        ("material_indices", dict(material_indices=np.zeros(3, np.int32))),  # one per triangle: 2 needed
        ("material_indices", dict(material_indices=np.zeros((2, 2), np.int32))),
    ],
)
def test_wrong_shapes(arg, kwargs):
    with pytest.raises(ValueError) as excinfo:
        build_and_render(**kwargs)
    assert_value_error(excinfo, arg)


@pytest.mark.parametrize(
    "arg, kwargs",
    [
        ("positions", dict(positions=np.array([["a", "b", "c"]] * 4))),
        ("positions", dict(positions=np.array([[None, None, None]] * 4, dtype=object))),
        ("triangles", dict(triangles=np.array([["x", "y", "z"]] * 2))),
        ("triangles", dict(triangles=np.array([[object(), 1, 2]] * 2, dtype=object))),
        ("normals", dict(normals=np.array([["n", "n", "n"]] * 4))),
        ("uvs", dict(uvs=np.array([["u", "v"]] * 4))),
    ],
)
def test_non_numeric_dtypes(arg, kwargs):
    with pytest.raises(ValueError) as excinfo:
        build_and_render(**kwargs)
    assert_value_error(excinfo, arg)


def test_object_array_of_numbers_is_rejected_cleanly_or_accepted():
    positions = QUAD_P.astype(object)
    try:
        result = build_and_render(positions=positions)
    except ValueError as e:
        assert "positions" in str(e)
    else:
        np.testing.assert_array_equal(result.image, reference_quad_render().image)


@pytest.mark.parametrize(
    "triangles",
    [
        np.array([[0, 1, 4], [0, 2, 3]]),
        np.array([[0, 1, 2], [0, 2, 10**6]]),
        np.array([[0, 1, -1], [0, 2, 3]]),
        np.array([[0, 1, 2], [-(2**31), 2, 3]], np.int64),
        np.array([[0, 1, 2], [2**32, 2, 3]], np.int64),
    ],
    ids=["one-past", "huge", "minus-one", "int32-min", "wraps-to-0-as-uint32"],
)
def test_triangle_index_out_of_range(triangles):
    with pytest.raises(ValueError) as excinfo:
        build_and_render(triangles=triangles)
    assert_value_error(excinfo, "triangles")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("arg", ["positions", "normals", "uvs"])
def test_non_finite_values(arg, bad):
    arrays = dict(positions=QUAD_P.copy(), normals=QUAD_N.copy(), uvs=QUAD_UV.copy())
    arrays[arg][1, 0] = bad
    with pytest.raises(ValueError) as excinfo:
        build_and_render(**arrays)
    assert_value_error(excinfo, arg)


def test_degenerate_triangles_are_skipped_and_counted():
    positions = np.vstack([QUAD_P, [[5.0, 5.0, 0.0], [6.0, 6.0, 0.0], [7.0, 7.0, 0.0]]])
    triangles = np.vstack([QUAD_T, [[0, 0, 1], [4, 5, 6], [2, 2, 2]]])  # repeated index, collinear, a point
    scene = world_scene()
    add_object(scene, positions, triangles)
    res = render_small(scene)
    assert res.stats["triangles_degenerate"] == 3
    np.testing.assert_array_equal(res.image, reference_quad_render().image)


def test_mesh_with_zero_triangles():
    scene = world_scene()
    try:
        add_object(scene, QUAD_P, np.zeros((0, 3), np.int32))
    except ValueError as e:  # rejecting it is allowed, if it says why
        assert "triangles" in str(e)
        return
    res = render_small(scene)
    assert np.all(res.passes["object"] == -1)
    np.testing.assert_allclose(res.image, np.broadcast_to([0.2, 0.3, 0.4, 1.0], res.image.shape), atol=1e-6)


def test_mesh_with_zero_vertices_and_triangles():
    scene = world_scene()
    try:
        add_object(scene, np.zeros((0, 3)), np.zeros((0, 3), np.int32))
    except ValueError as e:
        assert "positions" in str(e) or "triangles" in str(e)
        return
    assert np.all(render_small(scene).passes["object"] == -1)


# A quad with small non-negative integer coordinates, so that every numeric dtype can hold them exactly.
INT_P, INT_T, INT_N, INT_UV = rect((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


@pytest.mark.parametrize(
    "dtype", [np.float32, np.float64, np.float16, np.int8, np.int32, np.int64, np.uint8, np.uint16, np.uint64]
)
@pytest.mark.parametrize("order", ["C", "F"])
def test_position_dtypes_and_orders_are_accepted(dtype, order):
    ref = build_and_render(INT_P.astype(np.float32), INT_T, normals=INT_N, uvs=INT_UV)
    assert (ref.passes["object"] >= 0).sum() == 8 * 8
    res = build_and_render(
        np.array(INT_P, dtype=dtype, order=order),
        INT_T,
        normals=np.array(INT_N, dtype=dtype, order=order),
        uvs=np.array(INT_UV, dtype=dtype, order=order),
    )
    np.testing.assert_array_equal(res.image, ref.image)
    np.testing.assert_array_equal(res.passes["object"], ref.passes["object"])


@pytest.mark.parametrize(
    "dtype", [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]
)
@pytest.mark.parametrize("order", ["C", "F"])
def test_index_dtypes_and_orders_are_accepted(dtype, order):
    ref = build_and_render(INT_P, INT_T, material_indices=[0, 1])
    res = build_and_render(
        np.asfortranarray(INT_P) if order == "F" else INT_P,
        np.array(INT_T, dtype=dtype, order=order),
        material_indices=np.array([0, 1], dtype=dtype),
    )
    np.testing.assert_array_equal(res.image, ref.image)


def test_float_triangle_indices():
    """Integral float indices may be accepted; fractional ones must not be silently truncated."""
    try:
        res = build_and_render(INT_P, INT_T.astype(np.float64))
    except ValueError as e:
        assert "triangles" in str(e)
    else:
        np.testing.assert_array_equal(res.image, build_and_render(INT_P, INT_T).image)
    with pytest.raises(ValueError) as excinfo:
        build_and_render(INT_P, INT_T + 0.5)
    assert_value_error(excinfo, "triangles")


def test_non_contiguous_views_are_accepted():
    big = np.zeros((8, 6))
    big[::2, ::2] = QUAD_P
    positions = big[::2, ::2]
    assert not positions.flags.c_contiguous
    res = build_and_render(positions=positions, triangles=QUAD_T[:, ::-1][:, ::-1])
    np.testing.assert_array_equal(res.image, reference_quad_render().image)


# ---------------------------------------------------------------------------------------------- instances


@pytest.mark.parametrize("mesh_id", [1, 99, -1, -2])
def test_instance_of_missing_mesh(mesh_id):
    scene = world_scene()
    scene.add_mesh(QUAD_P, QUAD_T)
    with pytest.raises(ValueError) as excinfo:
        scene.add_instance(mesh_id)
        render_small(scene)
    assert_value_error(excinfo, "mesh")


@pytest.mark.parametrize(
    "transform",
    [
        np.eye(3),
        np.eye(4)[:3],
        np.full((4, 4), np.nan),
        np.array([[1, 0, 0, np.inf], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
        np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0.5, 0, 0, 1]]),
        np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 2]]),
        # a scale of 1e-5 turned 45 degrees both sides: rays' rounding in object space grows ~1e5-fold
        np.array(
            [[-0.5 + 5e-6, -0.5 - 5e-6, 0, 0], [0.5 + 5e-6, 0.5 - 5e-6, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
        ),
    ],
    ids=["3x3", "3x4", "nan", "inf", "projective", "w=2", "sheared near-zero scale"],
)
def test_bad_instance_transform(transform):
    scene = world_scene()
    mesh = scene.add_mesh(QUAD_P, QUAD_T)
    with pytest.raises(ValueError) as excinfo:
        scene.add_instance(mesh, transform=transform)
        render_small(scene)
    assert_value_error(excinfo, "transform")


def test_material_slot_beyond_material_list_renders_default_grey():
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.5, transparent=True)  # L = 1.5: top band, value 1
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    red = scene.add_material(base_color=(1.0, 0.0, 0.0))
    add_object(scene, QUAD_P, QUAD_T, material_indices=[5, 5])  # slot 5: no scene material 5
    rp, rt, _, _ = rect((-1.5, 1.5, 0.0), (3.0, 0.0, 0.0), (0.0, 0.4, 0.0))
    add_object(scene, rp, rt, material_indices=[0, 3], materials=[red])  # slot 3 beyond the instance's map
    res = render_small(scene)
    hit = res.passes["object"] >= 0
    rgb = res.image[..., :3]
    quad = hit[12:20, 12:20]
    assert quad.all()
    grey = rgb[16, 16]
    assert grey[0] == grey[1] == grey[2] and 0.3 < grey[0] < 1.0, grey
    np.testing.assert_array_equal(rgb[12:20, 12:20], np.broadcast_to(grey, (8, 8, 3)))
    # The strip: triangle 0 (slot 0 -> red) and triangle 1 (slot 3 -> default grey).
    strip = rgb[1:4, 5:27].reshape(-1, 3)
    colours = {tuple(c) for c in np.round(strip, 5)}
    assert colours == {(1.0, 0.0, 0.0), tuple(np.round(grey, 5))}, colours


def test_instance_materials_naming_missing_scene_material():
    scene = world_scene()
    scene.add_material()
    mesh = scene.add_mesh(QUAD_P, QUAD_T, material_indices=[0, 0])
    try:
        scene.add_instance(mesh, materials=[7])
        res = render_small(scene)
    except ValueError as e:
        assert "material" in str(e)
    else:
        assert np.all(res.passes["object"][12:20, 12:20] >= 0)


# ------------------------------------------------------------------------------------ lights, materials


def test_unknown_light_type():
    scene = world_scene()
    with pytest.raises(ValueError) as excinfo:
        scene.add_light("laser", position=(0.0, 0.0, 1.0))
    assert_value_error(excinfo, "laser", "type")


def test_unknown_area_shape():
    scene = world_scene()
    with pytest.raises(ValueError) as excinfo:
        scene.add_light("area", position=(0.0, 0.0, 2.0), direction=(0.0, 0.0, -1.0), shape="hexagon")
    assert_value_error(excinfo, "shape", "hexagon")


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        (dict(direction=(0.0, 0.0, 0.0)), "direction"),
        (dict(direction=(np.nan, 0.0, -1.0)), "direction"),
        (dict(energy=np.inf), "energy"),
        (dict(spot_scale=(1.0, 0.0, 1.0)), "spot_scale"),
        (dict(spot_scale=(1.0, 1.0, -2.0)), "spot_scale"),
        (dict(spot_scale=(np.nan, 1.0, 1.0)), "spot_scale"),
        (dict(spot_scale=(1.0, 1.0)), "spot_scale"),
    ],
)
def test_bad_light_values(kwargs, arg):
    scene = world_scene()
    with pytest.raises(ValueError) as excinfo:
        scene.add_light("sun", **kwargs)
        add_object(scene, QUAD_P, QUAD_T)
        render_small(scene)
    assert_value_error(excinfo, arg)


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        (dict(bands=-1), "bands"),
        (dict(bands=65537), "bands"),  # as RenderSettings.bands: floor(L · bands) overflowed int at 2**31 - 1
        (dict(thresholds=[0.5, 0.2]), "thresholds"),
        (dict(thresholds=[0.2, np.nan]), "thresholds"),
        (dict(texture=np.zeros((4, 4, 2), np.float32)), "texture"),
        (dict(texture=np.zeros((0, 4, 4), np.float32)), "texture"),
        (dict(texture=np.zeros((4, 4), np.float32)), "texture"),
    ],
)
def test_bad_material(kwargs, arg):
    scene = world_scene()
    with pytest.raises(ValueError) as excinfo:
        scene.add_material(**kwargs)
        add_object(scene, QUAD_P, QUAD_T, material_indices=[0, 0])
        render_small(scene)
    assert_value_error(excinfo, arg)


# ------------------------------------------------------------------------------------- settings, camera


def _settings_error(**kwargs):
    scene = world_scene()
    add_object(scene, QUAD_P, QUAD_T)
    with pytest.raises(ValueError) as excinfo:
        settings = celbound.RenderSettings(**{"width": 16, "height": 16, **kwargs})
        celbound.render(scene, settings)
    return excinfo


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        (dict(width=0), "width"),
        (dict(height=0), "height"),
        (dict(width=-5), "width"),
        (dict(height=-1), "height"),
        (dict(bands=-1), "bands"),
        (dict(bands=0), "bands"),
        (dict(quantizer="median"), "quantizer"),
        (dict(quantizer="tau", tau=0.0), "tau"),
        (dict(quantizer="tau", tau=-0.1), "tau"),
    ],
)
def test_bad_settings(kwargs, arg):
    assert_value_error(_settings_error(**kwargs), arg)


@pytest.mark.parametrize("attr, value", [("width", 0), ("height", -3), ("bands", -2), ("quantizer", "nope")])
def test_bad_settings_set_after_construction(attr, value):
    scene = world_scene()
    add_object(scene, QUAD_P, QUAD_T)
    settings = analytic_settings(16, 16)
    with pytest.raises(ValueError) as excinfo:
        setattr(settings, attr, value)
        celbound.render(scene, settings)
    assert_value_error(excinfo, attr)


def test_huge_resolution_is_refused_without_crashing():
    """10^6 x 10^6 pixels: ValueError or MemoryError, quickly, in a child process so a crash is seen."""
    code = textwrap.dedent("""
        import celbound
        scene = celbound.Scene()
        try:
            celbound.render(scene, celbound.RenderSettings(width=10**6, height=10**6))
        except (ValueError, MemoryError) as e:
            print("REFUSED", type(e).__name__, e)
        else:
            print("RENDERED")
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"child died with {proc.returncode}: {proc.stderr[-2000:]}"
    assert proc.stdout.startswith("REFUSED"), proc.stdout + proc.stderr


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        (dict(type="fisheye"), "type"),
        (dict(sensor_fit="diagonal"), "sensor_fit"),
        (dict(lens=0.0), "lens"),
        (dict(lens=-50.0), "lens"),
        (dict(type="orthographic", ortho_scale=0.0), "ortho_scale"),
        # Positive but denormal: the projection overflows, and rasterised and traced visibility part.
        (dict(lens=1e-39), "lens"),
        (dict(sensor_width=1.5e-39), "sensor_width"),
        (dict(sensor_height=1e-39, sensor_fit="vertical"), "sensor_height"),
        (dict(pixel_aspect=5.8e-39), "pixel_aspect"),
        (dict(pixel_aspect=1e5), "pixel_aspect"),
        (dict(type="orthographic", ortho_scale=1e-30), "ortho_scale"),
        (dict(transform=np.full((4, 4), np.nan)), "transform"),
        (dict(transform=np.eye(3)), "transform"),
    ],
)
def test_bad_camera(kwargs, arg):
    scene = world_scene()
    add_object(scene, QUAD_P, QUAD_T)
    with pytest.raises(ValueError) as excinfo:
        scene.set_camera(**{"transform": TOP_DOWN, **kwargs})
        render_small(scene)
    assert_value_error(excinfo, arg)


def test_bad_camera_matrices():
    scene = world_scene()
    with pytest.raises(ValueError) as excinfo:
        scene.set_camera_matrices(np.eye(3), np.eye(4))
    assert_value_error(excinfo, "view")
    with pytest.raises(ValueError) as excinfo:
        scene.set_camera_matrices(np.eye(4), np.zeros((4, 3)))
    assert_value_error(excinfo, "projection")


# ---------------------------------------------------------------------------------------------- odd scenes


def test_empty_scene_renders_the_background():
    res = render_small(world_scene(), outline=True, shadows=True, bounces=1)
    np.testing.assert_allclose(res.image, np.broadcast_to([0.2, 0.3, 0.4, 1.0], (32, 32, 4)), atol=1e-6)
    assert np.all(res.passes["object"] == -1) and np.all(res.passes["band"] == -1)
    assert np.all(np.isposinf(res.passes["depth"]))
    np.testing.assert_array_equal(res.passes["outline"], 0.0)
    assert res.stats["triangles"] == 0 and res.stats["rays_primary"] + res.stats["pixels_culled"] == 32 * 32
    assert res.stats["rays_primary"] == 0  # nothing to meet: image-space pruning culls every tile


def test_scene_with_mesh_but_no_instance_renders_the_background():
    scene = world_scene()
    scene.add_mesh(QUAD_P, QUAD_T)
    res = render_small(scene)
    assert np.all(res.passes["object"] == -1)


def test_default_camera_and_world_render():
    """No set_camera / set_world at all: the documented defaults give some image, not an error."""
    scene = celbound.Scene()
    add_object(scene, QUAD_P, QUAD_T)
    res = celbound.render(scene, celbound.RenderSettings(width=16, height=16))
    assert res.image.shape == (16, 16, 4) and np.all(np.isfinite(res.image))


def test_camera_inside_a_closed_mesh():
    scene = world_scene()
    sp, st, sn = uv_sphere(5.0, n_lon=32, n_lat=16)
    _, inst = add_object(scene, sp, st, normals=sn)
    scene.add_light("point", position=(0.0, 0.0, 1.0), energy=500.0)
    scene.set_camera(transform=np.eye(4), type="perspective", lens=20.0)
    res = render_small(scene, shadows=True, bounces=1, bounce_samples=2, outline=True)
    assert np.all(np.isfinite(res.image))
    assert np.all(res.passes["object"] == inst), "every ray from inside a closed sphere hits it"
    assert np.all(res.passes["band"] >= 0)


def test_camera_and_light_on_the_geometry():
    """Degenerate set-ups: the camera sitting exactly on a triangle; a point light exactly on it too."""
    scene = world_scene()
    add_object(scene, QUAD_P, QUAD_T)
    scene.add_light("point", position=(0.0, 0.0, 0.0), energy=100.0)  # exactly on the quad
    scene.set_camera(transform=np.eye(4), type="perspective")  # camera on the quad, looking down through it
    res = render_small(scene, shadows=True, bounces=1, bounce_samples=2)
    assert np.all(np.isfinite(res.image))


# --------------------------------------------------------------------------------- pathological geometry

PATHOLOGICAL = {
    # 5000 copies of one triangle: every centroid the same, no split can separate them.
    "identical-triangles": "p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]] * 5000, float)\n"
    "t = np.arange(len(p)).reshape(-1, 3)",
    # Nested triangles sharing a centroid, sizes over 12 orders of magnitude.
    "same-centroid": "s = np.logspace(-6, 6, 3000)[:, None, None]\n"
    "p = (np.array([[-1, -1, 0], [2, -1, 0], [-1, 2, 0]], float) * s).reshape(-1, 3)\n"
    "t = np.arange(len(p)).reshape(-1, 3)",
    # Coordinates whose squares overflow float32.
    "huge-coordinates": "p = np.array([[-1e30, -1e30, 0], [1e30, -1e30, 0], [0, 1e30, 0], [0, 0, 1e37]])\n"
    "t = np.array([[0, 1, 2], [0, 1, 3]])",
    # Slivers: long, needle-thin triangles crossing the view.
    "slivers": "rng = np.random.default_rng(0)\n"
    "a = rng.uniform(-3, 3, (2000, 3)); b = -a; c = a + 1e-7\n"
    "p = np.stack([a, b, c], 1).reshape(-1, 3)\n"
    "t = np.arange(len(p)).reshape(-1, 3)",
    # Every triangle degenerate.
    "all-degenerate": "p = np.zeros((300, 3))\nt = np.arange(300).reshape(-1, 3)",
}


@pytest.mark.parametrize("case", list(PATHOLOGICAL))
def test_pathological_geometry_renders_or_is_refused_without_crashing(case):
    """In a child process with a time limit: a crash or a hang fails this test, not the whole run."""
    code = (
        "import numpy as np, celbound\n"
        + PATHOLOGICAL[case]
        + "\n"
        + textwrap.dedent("""
        scene = celbound.Scene()
        scene.set_world(color=(0.2, 0.3, 0.4), strength=1.0)
        try:
            mesh = scene.add_mesh(p, t)
        except ValueError as e:
            assert "positions" in str(e) or "triangles" in str(e), e
            print("REFUSED", e)
            raise SystemExit(0)
        scene.add_instance(mesh)
        scene.add_light("sun", direction=(0.3, 0.2, -1.0), energy=3.0)
        scene.set_camera(transform=[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 8], [0, 0, 0, 1]],
                         type="perspective", lens=20.0)
        settings = celbound.RenderSettings(width=48, height=32, bounces=1, bounce_samples=2)
        res = celbound.render(scene, settings)
        assert np.all(np.isfinite(res.image)), "non-finite pixels"
        print("RENDERED", int((res.passes["object"] >= 0).sum()), res.stats["triangles_degenerate"])
    """)
    )
    # 600 s: "identical-triangles" puts 5,000 coincident triangles in one BVH leaf, so each of the irradiance
    # cache's ~1.4 M build rays that meets them tests all 5,000: 130-170 s on a loaded 2-core machine.
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"child exited with {proc.returncode}: {proc.stderr[-3000:]}"
    assert proc.stdout.startswith(("REFUSED", "RENDERED")), proc.stdout


@pytest.mark.parametrize(
    "setting, value",
    [
        ("width", 48.5),
        ("width", 2**31),
        ("bands", 2**31),
        ("seed", -1),
        ("seed", 2**64),
        ("region", (0, 0, float("nan"), 4)),
    ],
)
def test_a_setting_of_the_wrong_type_or_range_is_named_in_a_type_error(setting, value):
    """pybind11's own cast error names neither ("Unable to cast … to C++ type '?'", a RuntimeError)."""
    with pytest.raises(TypeError, match=rf"RenderSettings\.{setting}: cannot take"):
        celbound.RenderSettings(**{setting: value})
    s = celbound.RenderSettings()
    with pytest.raises(TypeError, match=rf"RenderSettings\.{setting}: cannot take"):
        setattr(s, setting, value)


def test_an_irradiance_volume_resolution_of_non_integers_is_a_value_error():
    with pytest.raises(ValueError, match="resolution must be three integers"):
        celbound.Scene().add_irradiance_volume((0, 0, 0), (1, 1, 1), (2.5, 2, 2))


def test_cancel_answers_by_python_truthiness():
    scene = celbound.Scene()
    with pytest.raises(celbound.CancelledError):
        celbound.render(scene, celbound.RenderSettings(width=8, height=8), cancel=lambda: "yes")
    celbound.render(scene, celbound.RenderSettings(width=8, height=8), cancel=lambda: [])
