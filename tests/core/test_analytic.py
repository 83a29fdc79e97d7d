"""Analytic checks of the shading model (docs/python-api.md "Shading", DESIGN.md "The shading model").

Unless a test says otherwise: shadows off, no bounces, world strength 0, outlines off, so
L = (1/pi) * sum max(0, n.l) * E, and the band pass shows the quantized L.
"""

from __future__ import annotations

import math

import celbound
import numpy as np
import pytest

from .scenes import (
    TAU,
    TOP_DOWN,
    add_object,
    analytic_settings,
    dark_scene,
    hit_plane_z,
    look_at,
    normalize,
    ortho_rays,
    pixel_size_ortho,
    plane,
    rect,
    rotate,
    set_ortho_camera,
    transitions,
    translate,
    uv_sphere,
)

# ---------------------------------------------------------------------------------------------- sphere


@pytest.mark.parametrize("phi_deg", [60.0, 40.0, -45.0])
def test_sphere_two_band_boundary_is_where_cos_is_one_half(phi_deg):
    """Sun of energy pi: L = n.l, and with 2 uniform bands the terminator of the bands is at n.l = 0.5.

    The sun lies in the xz plane at angle phi from the view axis, l = (sin phi, 0, cos phi). On the
    equator row (y = 0) a visible point at angle alpha from the view axis has n.l = cos(alpha - phi), so the
    band boundary is at alpha = phi - 60 deg, x = R sin(phi - 60 deg): for phi = 60 deg that is the centre
    of the sphere. The limb on the lit side has n.l = cos(90 deg - |phi|) > 0.5, so the row crosses the
    boundary exactly once.
    """
    W = H = 160
    ortho_scale, R = 4.0, 1.6
    phi = math.radians(phi_deg)
    light = np.array([math.sin(phi), 0.0, math.cos(phi)])

    scene = dark_scene()
    positions, triangles, normals = uv_sphere(R, n_lon=192, n_lat=96, pole_axis="y")
    add_object(scene, positions, triangles, normals=normals)
    scene.add_light("sun", direction=tuple(-light), energy=math.pi)
    set_ortho_camera(scene, TOP_DOWN, ortho_scale)
    result = celbound.render(scene, analytic_settings(W, H, bands=2))
    band = result.passes["band"]

    pix = pixel_size_ortho(W, H, ortho_scale)
    origins, _ = ortho_rays(TOP_DOWN, W, H, ortho_scale)
    x, y = origins[..., 0], origins[..., 1]
    r2 = x**2 + y**2
    z = np.sqrt(np.maximum(R**2 - r2, 0.0))
    ndotl = (x * light[0] + z * light[2]) / R

    # Whole image, away from the limb and from the boundary (tessellation moves both by far less than this).
    r = np.sqrt(r2)
    safe = (r < R - 2 * pix) & (np.abs(ndotl - 0.5) > 0.03)
    expected = (ndotl >= 0.5).astype(np.int32)
    assert np.array_equal(band[safe], expected[safe]), "bands disagree with L = n.l away from the boundary"
    assert np.all(band[r > R + 2 * pix] == -1), "background must have band -1"

    # The central row: analytic crossing (continuous pixel coordinate) vs rendered transition.
    row = H // 2
    yr = y[row, 0]
    rho = math.sqrt(R**2 - yr**2)
    xs = np.linspace(-rho, rho, 200001)
    f = (xs * light[0] + np.sqrt(np.maximum(rho**2 - xs**2, 0.0)) * light[2]) / R - 0.5
    crossing = np.nonzero(np.diff(np.sign(f)) != 0)[0]
    assert len(crossing) == 1, "test set-up: the row should cross the boundary once"
    u_analytic = xs[crossing[0]] / pix + W / 2.0
    if phi_deg == 60.0:
        assert abs(u_analytic - W / 2.0) < 0.05  # the simple case: boundary through the centre

    u_rendered = transitions(band[row], band[row] >= 0)
    assert len(u_rendered) == 1, f"expected one band transition on the centre row, got {u_rendered}"
    assert abs(u_rendered[0] - u_analytic) <= 1.0, (u_rendered, u_analytic)
    # The lit side is the side the sun is on.
    left, right = band[row, int(u_rendered[0]) - 3], band[row, int(u_rendered[0]) + 2]
    assert (left, right) == ((0, 1) if phi_deg > 0 else (1, 0))


# ---------------------------------------------------------------------------------------------- plane


PLANE_W = PLANE_H = 128
PLANE_ORTHO = 8.0


def _plane_world_xy():
    origins, direction = ortho_rays(TOP_DOWN, PLANE_W, PLANE_H, PLANE_ORTHO)
    p = hit_plane_z(origins, direction, 0.0)
    return p


def _analytic_plane_L(kind, p):
    """(expected L per pixel, mask of pixels whose expectation is robust) for a light over the z=0 plane."""
    n = np.array([0.0, 0.0, 1.0])
    if kind == "sun":
        d = normalize((0.3, -0.4, -1.0))
        E = 2.5
        L = np.full(p.shape[:2], E * max(0.0, float(-d @ n)) / math.pi)
        return L, np.ones(p.shape[:2], bool)
    if kind in ("point", "spot"):
        pos = np.array([0.7, -0.4, 2.0]) if kind == "point" else np.array([0.0, 0.0, 2.5])
        P = 120.0 if kind == "point" else 150.0
        to_light = pos - p
        d2 = np.einsum("...i,...i", to_light, to_light)
        cos_s = to_light[..., 2] / np.sqrt(d2)
        L = P / (4.0 * math.pi * d2) * np.maximum(cos_s, 0.0) / math.pi
        robust = np.ones(p.shape[:2], bool)
        if kind == "spot":
            half = 0.6  # spot_size 1.2 (full cone), blend 0: factor 1 inside, 0 outside
            # angle between the spot's axis (0, 0, -1) and the ray light -> point
            angle = np.arccos(np.clip(to_light[..., 2] / np.sqrt(d2), -1.0, 1.0))
            L = np.where(angle < half, L, 0.0)
            robust = np.abs(angle - half) > 0.02
        return L, robust
    if kind == "area":
        # Exact: Lambert's formula over the 0.02 m square (every corner lies above the plane's horizon),
        # radiance P / (pi A); L = (radiance / 2) |sum over edges of angle * (edge normal . n)| / pi.
        pos = np.array([0.3, 0.2, 2.0])
        axis = normalize((0.2, 0.0, -1.0))
        P, size = 60.0, 0.02
        x = np.array([1.0, 0.0, 0.0]) - axis * axis[0]
        x /= np.linalg.norm(x)
        y = np.cross(-axis, x)
        corners = [pos + (sx * x + sy * y) * size / 2 for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        total = np.zeros(p.shape[:2])
        for i in range(4):
            a, b = corners[i - 1] - p, corners[i] - p
            c = np.cross(a, b)
            length = np.linalg.norm(c, axis=-1)
            total += np.arctan2(length, np.einsum("...i,...i", a, b)) * c[..., 2] / length
        front = np.einsum("...i,i", p - pos, axis) > 0.0
        E = np.where(front, P / (math.pi * size * size) * 0.5 * np.abs(total), 0.0)
        return E / math.pi, np.ones(p.shape[:2], bool)
    raise AssertionError(kind)


def _add_plane_light(scene, kind):
    if kind == "sun":
        scene.add_light("sun", direction=tuple(normalize((0.3, -0.4, -1.0))), energy=2.5)
    elif kind == "point":
        scene.add_light("point", position=(0.7, -0.4, 2.0), energy=120.0, radius=0.0)
    elif kind == "spot":
        scene.add_light(
            "spot",
            position=(0.0, 0.0, 2.5),
            direction=(0.0, 0.0, -1.0),
            energy=150.0,
            spot_size=1.2,
            spot_blend=0.0,
            radius=0.0,
        )
    elif kind == "area":
        # A small light: the spec's formula is taken from the light's centre.
        scene.add_light(
            "area",
            position=(0.3, 0.2, 2.0),
            direction=tuple(normalize((0.2, 0.0, -1.0))),
            energy=60.0,
            size=0.02,
        )


@pytest.mark.parametrize("kind", ["sun", "point", "spot", "area"])
def test_plane_lighting_value_matches_irradiance_formula(kind):
    """band * tau with tau = 2^-10 reads L to within one tau: L = E cos / pi (Cycles' units)."""
    scene = dark_scene()
    positions, triangles, _, _ = plane(20.0)
    add_object(scene, positions, triangles)  # no normals: flat shading, n = +Z
    _add_plane_light(scene, kind)
    set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
    result = celbound.render(scene, analytic_settings(PLANE_W, PLANE_H, quantizer="tau", tau=TAU))
    band = result.passes["band"]
    assert np.all(band >= 0), "the plane fills the view"

    L, robust = _analytic_plane_L(kind, _plane_world_xy())
    assert L.max() > 0.2 and robust.mean() > 0.8  # the test looks at real values
    measured = band * TAU
    # floor(L / tau) * tau lies in (L - tau, L]; 1e-5 absorbs float32 rounding of L itself.
    err = measured - L
    bad = robust & ((err > 1e-5) | (err < -TAU - 1e-5))
    assert not bad.any(), (
        f"{bad.sum()} pixels off; worst measured-analytic {err[robust].min():.5f} .. {err[robust].max():.5f}"
    )
    if kind == "spot":
        outside = robust & (L == 0.0)
        assert outside.any() and np.all(band[outside] == 0), "outside the cone the spot adds nothing"


@pytest.mark.parametrize("kind", ["sun", "point", "spot"])
def test_light_transform_equals_position_and_direction(kind):
    """add_light(type, transform=M): position = translation of M, direction = -Z axis of M."""
    pos = np.array([0.5, -0.3, 2.2])
    rot = rotate("x", 0.35) @ rotate("y", -0.25)
    direction = -rot[:3, 2]
    matrix = translate(pos) @ rot
    extra = {
        "sun": {},
        "point": {"radius": 0.0},
        "spot": {"spot_size": 1.4, "spot_blend": 0.1, "radius": 0.0},
    }
    energy = {"sun": 2.0, "point": 100.0, "spot": 150.0}[kind]

    images = []
    for use_matrix in (False, True):
        scene = dark_scene()
        positions, triangles, _, _ = plane(20.0)
        add_object(scene, positions, triangles)
        if use_matrix:
            scene.add_light(kind, transform=matrix, energy=energy, **extra[kind])
        elif kind == "sun":
            scene.add_light(kind, direction=tuple(direction), energy=energy)
        else:
            kw = dict(position=tuple(pos), energy=energy, **extra[kind])
            if kind == "spot":
                kw["direction"] = tuple(direction)
            scene.add_light(kind, **kw)
        set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
        res = celbound.render(scene, analytic_settings(64, 64, quantizer="tau", tau=TAU))
        images.append(res.passes["band"])
    # Same light from two descriptions: allow one tau where float paths differ.
    assert np.abs(images[0].astype(int) - images[1].astype(int)).max() <= 1
    assert images[0].max() > 100


# ---------------------------------------------------------------------------------------------- quantizers


@pytest.mark.parametrize(
    "L, settings_kw, material_kw, band_expected, value_expected",
    [
        (0.7, dict(bands=2), {}, 1, 1.0),
        (0.7, dict(bands=4), {}, 2, 2.0 / 3.0),
        (0.7, dict(bands=5), {}, 3, 0.75),
        (1.3, dict(bands=3), {}, 2, 1.0),  # clamped to B - 1
        (0.7, dict(quantizer="tau", tau=0.15), {}, 4, 0.6),
        (1.3, dict(quantizer="tau", tau=0.25), {}, 5, 1.0),  # value min(1, band * tau)
        (0.7, dict(bands=2), dict(thresholds=[0.2, 0.5, 0.9]), 2, 2.0 / 3.0),
        (0.7, dict(quantizer="tau", tau=0.15), dict(thresholds=[0.2, 0.5, 0.9]), 2, 2.0 / 3.0),
        (0.7, dict(bands=2), dict(bands=5), 3, 0.75),  # a material's bands override the settings
    ],
)
def test_quantizers_and_band_colour(L, settings_kw, material_kw, band_expected, value_expected):
    """Band index per quantizer and colour = mix(shade_color, base_color, value)."""
    base, shade = np.array([0.9, 0.6, 0.3]), np.array([0.1, 0.2, 0.4])
    scene = dark_scene()
    mat = scene.add_material(base_color=tuple(base), shade_color=tuple(shade), **material_kw)
    positions, triangles, _, _ = plane(20.0)
    add_object(scene, positions, triangles, material_indices=np.zeros(2, np.int32), materials=[mat])
    scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=L * math.pi)
    set_ortho_camera(scene, TOP_DOWN, 8.0)
    result = celbound.render(scene, analytic_settings(32, 32, **settings_kw))
    assert np.all(result.passes["band"] == band_expected)
    expected_rgb = shade + (base - shade) * value_expected
    np.testing.assert_allclose(result.image[..., :3], np.broadcast_to(expected_rgb, (32, 32, 3)), atol=1e-5)
    np.testing.assert_array_equal(result.image[..., 3], 1.0)


# ---------------------------------------------------------------------------------------------- shadows


@pytest.mark.parametrize("sx, sy", [(1.5, 0.8)])
def test_instanced_ellipsoid_shadow(sx, sy):
    """Shadow rays go through instance transforms: a unit sphere instanced with scale (sx, sy, 1) 2 units
    above the plane casts the ellipse x^2/sx^2 + y^2/sy^2 < 1 under an overhead sun."""
    W = H = 160
    ortho_scale, elevation = 8.0, math.radians(30.0)
    scene = dark_scene()
    pp, pt, _, _ = plane(20.0)
    add_object(scene, pp, pt, object_id=1)
    sp, st, sn = uv_sphere(1.0, n_lon=128, n_lat=64)
    add_object(
        scene, sp, st, normals=sn, object_id=2, transform=translate((0.0, 0.0, 2.5)) @ np.diag([sx, sy, 1, 1])
    )
    scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=math.pi)
    cam = look_at((0.0, -10.0 * math.cos(elevation), 10.0 * math.sin(elevation)), (0.0, 0.0, 0.0))
    set_ortho_camera(scene, cam, ortho_scale)
    result = celbound.render(scene, analytic_settings(W, H, bands=2, shadows=True))
    band, obj = result.passes["band"], result.passes["object"]
    origins, direction = ortho_rays(cam, W, H, ortho_scale)
    p = hit_plane_z(origins, direction, 0.0)
    e = np.sqrt((p[..., 0] / sx) ** 2 + (p[..., 1] / sy) ** 2)
    on_plane = obj == 1
    assert (on_plane & (e < 0.9)).sum() > 300
    assert np.all(band[on_plane & (e < 0.9)] == 0)
    assert np.all(band[on_plane & (e > 1.1)] == 1)


@pytest.mark.parametrize("camera_below", [False, True])
@pytest.mark.parametrize("with_normals", [False, True])
def test_plane_is_not_lit_through_its_back(camera_below, with_normals):
    """Shading uses the normal facing the camera: a plane lit from above is dark seen from below."""
    scene = dark_scene()
    pp, pt, pn, _ = plane(20.0)
    add_object(scene, pp, pt, normals=pn if with_normals else None)
    scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=math.pi)
    cam = rotate("x", math.pi) @ TOP_DOWN if camera_below else TOP_DOWN  # at z = -10 looking up
    set_ortho_camera(scene, cam, 4.0)
    res = celbound.render(scene, analytic_settings(16, 16, bands=2))
    assert np.all(res.passes["band"] == (0 if camera_below else 1))
    np.testing.assert_allclose(res.passes["normal"][..., 2], -1.0 if camera_below else 1.0)


def test_sphere_shadow_on_plane_under_overhead_sun():
    """Sun straight down, sphere (R = 1, centre 2 above the plane): the shadow is the disc x^2 + y^2 < R^2.

    An orthographic camera 30 deg above the horizon sees the plane under the sphere (the sphere's image lies
    above the shadow's image). L = 1 lit (band 1 of 2), 0 in shadow (band 0).
    """
    W = H = 192
    ortho_scale, R, elevation = 6.0, 1.0, math.radians(30.0)
    scene = dark_scene()
    pp, pt, _, _ = plane(20.0)
    add_object(scene, pp, pt, object_id=1)
    sp, st, sn = uv_sphere(R, center=(0.0, 0.0, 2.0), n_lon=128, n_lat=64)
    add_object(scene, sp, st, normals=sn, object_id=2)
    scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=math.pi)
    cam = look_at((0.0, -10.0 * math.cos(elevation), 10.0 * math.sin(elevation)), (0.0, 0.0, 0.0))
    set_ortho_camera(scene, cam, ortho_scale)
    result = celbound.render(scene, analytic_settings(W, H, bands=2, shadows=True))
    band, obj = result.passes["band"], result.passes["object"]

    origins, direction = ortho_rays(cam, W, H, ortho_scale)
    p = hit_plane_z(origins, direction, 0.0)
    r = np.hypot(p[..., 0], p[..., 1])
    on_plane = obj == 1

    # The pixel directly below the sphere centre (its plane point is the nearest to the origin).
    i0, j0 = np.unravel_index(np.argmin(r), r.shape)
    assert obj[i0, j0] == 1 and band[i0, j0] == 0, "the point under the sphere must be in shadow"
    # A pixel well outside the shadow's disc.
    far = on_plane & (r > 2.0 * R)
    assert far.any() and np.all(band[far] == 1)
    # Everywhere on the plane away from the shadow's edge.
    margin = 0.1  # > 3 px on the plane in x, > 1.5 px in y (the plane is foreshortened by sin 30 deg)
    assert np.all(band[on_plane & (r < R - margin)] == 0)
    assert np.all(band[on_plane & (r > R + margin)] == 1)

    # Along the row through the shadow's centre the boundary lies at x = +-R (1.5 px: tessellated
    # silhouette of the sphere plus the one-pixel quantization of the edge).
    row_band = band[i0]
    edges = transitions(row_band, on_plane[i0])
    pix = pixel_size_ortho(W, H, ortho_scale)
    expected = sorted(W / 2.0 + s * math.sqrt(R**2 - p[i0, 0, 1] ** 2) / pix for s in (-1, 1))
    assert len(edges) == 2, edges
    np.testing.assert_allclose(edges, expected, atol=1.5)


# ---------------------------------------------------------------------------------------------- ambient


@pytest.mark.parametrize("color, strength", [((1.0, 1.0, 1.0), 0.3125), ((0.2, 0.5, 0.8), 0.75)])
def test_ambient_is_world_luminance_and_background_is_world_colour(color, strength):
    luminance = 0.2126 * color[0] + 0.7152 * color[1] + 0.0722 * color[2]
    base, shade = np.array([0.9, 0.6, 0.3]), np.array([0.1, 0.2, 0.4])

    def build(transparent):
        scene = celbound.Scene()
        scene.set_world(color=color, strength=strength, transparent=transparent)
        mat = scene.add_material(base_color=tuple(base), shade_color=tuple(shade))
        pp, pt, _, _ = plane(1.5)
        add_object(scene, pp, pt, materials=[mat], material_indices=np.zeros(2, np.int32))
        sp, st, sn = uv_sphere(0.8, center=(0.5, 0.5, 1.0))
        add_object(scene, sp, st, normals=sn, materials=[mat], material_indices=np.zeros(len(st), np.int32))
        cam = look_at((3.0, -4.0, 5.0), (0.0, 0.0, 0.3))
        set_ortho_camera(scene, cam, 6.0)
        # Shadows on: the ambient term is unoccluded all the same.
        return celbound.render(scene, analytic_settings(96, 72, quantizer="tau", tau=TAU, shadows=True))

    res = build(False)
    band, obj, img = res.passes["band"], res.passes["object"], res.image
    hit, bg = obj >= 0, obj < 0
    assert hit.mean() > 0.2 and bg.mean() > 0.2
    L = luminance * strength
    measured = band[hit] * TAU
    assert np.all((measured <= L + 1e-5) & (measured > L - TAU - 1e-5)), (measured.min(), measured.max(), L)

    value = np.minimum(1.0, band[hit] * TAU)[:, None]
    # With no lights, both the shade and the lit colour take the world's chromaticity (docs/guide.md).
    tint = np.array(color) / luminance
    np.testing.assert_allclose(img[hit][:, :3], (shade + (base - shade) * value) * tint, atol=1e-5)
    np.testing.assert_array_equal(img[hit][:, 3], 1.0)
    np.testing.assert_allclose(
        img[bg], np.broadcast_to([*(np.array(color) * strength), 1.0], img[bg].shape), atol=1e-6
    )
    assert np.all(band[bg] == -1)

    res_t = build(True)
    np.testing.assert_array_equal(res_t.image[bg], 0.0)
    np.testing.assert_array_equal(res_t.image[hit], img[hit])
    np.testing.assert_array_equal(res_t.passes["band"], band)


# ---------------------------------------------------------------------------------------------- bounce


def _bounce_scene_render(
    bounces, seed=0, samples=16, floor_color=(1.0, 1.0, 1.0), sun=True, world=0.0, floor=True, indirect="path"
):
    """A white floor lit by an overhead sun, a wall standing on it (lit edge-on: n.l = 0, no direct light)."""
    scene = dark_scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=world)
    white = scene.add_material(base_color=(1.0, 1.0, 1.0), shade_color=(0.0, 0.0, 0.0))
    floor_mat = scene.add_material(base_color=floor_color, shade_color=(0.0, 0.0, 0.0))
    if floor:
        fp, ft, _, _ = plane(10.0)
        add_object(scene, fp, ft, object_id=1, materials=[floor_mat], material_indices=np.zeros(2, np.int32))
    wp, wt, wn, _ = rect((0.0, -2.0, 0.0), (0.0, 4.0, 0.0), (0.0, 0.0, 3.0))  # faces +X
    add_object(scene, wp, wt, object_id=2, materials=[white], material_indices=np.zeros(2, np.int32))
    if sun:
        scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=math.pi)
    set_ortho_camera(scene, look_at((8.0, 1.0, 4.0), (0.0, 0.0, 1.5)), 7.0)
    settings = analytic_settings(
        96,
        96,
        quantizer="tau",
        tau=TAU,
        shadows=True,
        bounces=bounces,
        bounce_samples=samples,
        seed=seed,
        indirect=indirect,
    )
    return celbound.render(scene, settings)


def test_one_bounce_lights_wall_in_shadow():
    no_bounce = _bounce_scene_render(0)
    wall = no_bounce.passes["object"] == 2
    assert wall.sum() > 500
    assert np.all(no_bounce.passes["band"][wall] == 0), "the wall gets no direct light"

    one = _bounce_scene_render(1)
    np.testing.assert_array_equal(one.passes["object"], no_bounce.passes["object"])
    L_wall = one.passes["band"][wall] * TAU
    # Half the cosine-weighted hemisphere of a vertical wall looks down at the floor (L = 1, albedo 1), so
    # E[L_indirect] is a little under 0.5 (the floor is finite). The bounds leave room for sampling noise.
    assert 0.25 < L_wall.mean() < 0.6, L_wall.mean()
    assert L_wall.max() <= 1.0 + TAU
    # The floor's own light is the sun's (the wall has nothing to give it back).
    floor = one.passes["object"] == 1
    assert np.median(one.passes["band"][floor] * TAU) == pytest.approx(1.0, abs=2 * TAU)


def test_cached_bounce_lights_wall_in_shadow_as_the_path_estimate_does():
    """The irradiance cache estimates the same one-bounce term: the wall's mean indirect light agrees with a
    many-sample path estimate (the cache interpolates probes a cell apart: 15% of the mean), without noise
    (no seed enters) and without bounce rays per pixel."""
    reference = _bounce_scene_render(1, samples=256)
    cached = _bounce_scene_render(1, indirect="cache", seed=7)
    wall = reference.passes["object"] == 2
    L_ref = reference.passes["band"][wall] * TAU
    L_cache = cached.passes["band"][wall] * TAU
    assert L_cache.mean() == pytest.approx(L_ref.mean(), rel=0.15)
    assert cached.stats["rays_bounce"] == 0 and cached.stats["indirect_probes"] > 0
    np.testing.assert_array_equal(
        cached.passes["band"], _bounce_scene_render(1, indirect="cache", seed=8).passes["band"]
    )


def test_bounce_is_deterministic_and_depends_on_seed():
    a = _bounce_scene_render(1, seed=0, samples=8)
    b = _bounce_scene_render(1, seed=0, samples=8)
    np.testing.assert_array_equal(a.image, b.image)
    for key in a.passes:
        np.testing.assert_array_equal(a.passes[key], b.passes[key], err_msg=key)
    c = _bounce_scene_render(1, seed=12345, samples=8)
    wall = a.passes["object"] == 2
    assert np.any(a.passes["band"][wall] != c.passes["band"][wall]), "the estimate must depend on the seed"


def test_spot_blend_is_cycles_smoothstep():
    """In the blend region the factor is smoothstep((cos a - cos h) / ((1 - cos h) * blend)), as Cycles 4."""
    size, blend, P, h = 1.2, 0.4, 150.0, 2.5
    scene = dark_scene()
    positions, triangles, _, _ = plane(20.0)
    add_object(scene, positions, triangles)
    scene.add_light(
        "spot",
        position=(0.0, 0.0, h),
        direction=(0.0, 0.0, -1.0),
        energy=P,
        spot_size=size,
        spot_blend=blend,
        radius=0.0,
    )
    set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
    band = celbound.render(scene, analytic_settings(PLANE_W, PLANE_H, quantizer="tau", tau=TAU)).passes[
        "band"
    ]
    p = _plane_world_xy()
    to_light = np.array([0.0, 0.0, h]) - p
    d2 = np.einsum("...i,...i", to_light, to_light)
    cos_a = to_light[..., 2] / np.sqrt(d2)
    cos_h = math.cos(size / 2)
    t = np.clip((cos_a - cos_h) / ((1 - cos_h) * blend), 0.0, 1.0)
    factor = t * t * (3 - 2 * t)
    L = P / (4 * math.pi * d2) * cos_a / math.pi * factor
    partial = (factor > 0.05) & (factor < 0.95)
    assert partial.sum() > 200
    err = band * TAU - L
    assert np.all((err <= 1e-5) & (err >= -TAU - 1e-5)), (err.min(), err.max())


def test_lights_add_and_colour_enters_by_luminance():
    """L is the sum over lights; a coloured light counts with luminance(color)."""

    def render_with(lights):
        scene = dark_scene()
        positions, triangles, _, _ = plane(20.0)
        add_object(scene, positions, triangles)
        for kind, kw in lights:
            scene.add_light(kind, **kw)
        set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
        res = celbound.render(scene, analytic_settings(PLANE_W, PLANE_H, quantizer="tau", tau=TAU))
        return res.passes["band"] * TAU

    sun = ("sun", dict(direction=(0.0, 0.0, -1.0), energy=1.0, color=(1.0, 0.5, 0.25)))
    point = ("point", dict(position=(1.0, 1.0, 2.0), energy=80.0, radius=0.0))
    L_sun, L_point, L_both = render_with([sun]), render_with([point]), render_with([sun, point])
    lum = 0.2126 * 1.0 + 0.7152 * 0.5 + 0.0722 * 0.25
    np.testing.assert_allclose(L_sun, lum / math.pi, atol=TAU + 1e-5)
    np.testing.assert_allclose(L_both, L_sun + L_point, atol=2 * TAU + 1e-5)  # two floors, each within tau
    assert L_point.max() > 0.3


def test_sphere_normal_pass_is_the_smooth_normal():
    W = H = 96
    R, ortho_scale = 1.6, 4.0
    scene = dark_scene()
    positions, triangles, normals = uv_sphere(R, n_lon=192, n_lat=96, pole_axis="y")
    add_object(scene, positions, triangles, normals=normals)
    set_ortho_camera(scene, TOP_DOWN, ortho_scale)
    res = celbound.render(scene, analytic_settings(W, H))
    origins, _ = ortho_rays(TOP_DOWN, W, H, ortho_scale)
    x, y = origins[..., 0], origins[..., 1]
    r2 = x**2 + y**2
    inner = r2 < (0.95 * R) ** 2
    expected = np.stack([x, y, np.sqrt(np.maximum(R**2 - r2, 0))], axis=-1) / R
    # Interpolated vertex normals of a 192 x 96 sphere stay within ~1e-3 of the true normal.
    np.testing.assert_allclose(res.passes["normal"][inner], expected[inner], atol=3e-3)
    np.testing.assert_allclose(res.passes["depth"][inner], 10.0 - expected[inner][:, 2] * R, atol=2e-3)


@pytest.mark.parametrize("a, b, c", [(2.0, 1.0, 0.5), (-2.0, 1.0, 0.5)], ids=["scale", "mirrored"])
def test_nonuniform_instance_scale_transforms_normals_by_the_inverse_transpose(a, b, c):
    """A unit sphere instanced with scale (a, b, c) is an ellipsoid: normal ~ (x/a^2, y/b^2, z/c^2).
    A negative scale mirrors the mesh (and flips its winding): the normals must still point outwards."""
    W = H = 96
    ortho_scale = 6.0
    scene = dark_scene()
    positions, triangles, normals = uv_sphere(1.0, n_lon=192, n_lat=96, pole_axis="y")
    m = np.diag([a, b, c, 1.0])
    add_object(scene, positions, triangles, normals=normals, transform=m)
    sun = normalize((0.4, 0.3, 1.0))
    scene.add_light("sun", direction=tuple(-sun), energy=math.pi)
    set_ortho_camera(scene, TOP_DOWN, ortho_scale)
    res = celbound.render(scene, analytic_settings(W, H, quantizer="tau", tau=TAU))
    origins, _ = ortho_rays(TOP_DOWN, W, H, ortho_scale)
    x, y = origins[..., 0], origins[..., 1]
    q = (x / a) ** 2 + (y / b) ** 2
    inner = q < 0.9**2
    z = c * np.sqrt(np.maximum(1 - q, 0))
    n = normalize(np.stack([x / a**2, y / b**2, z / c**2], axis=-1))
    assert inner.sum() > 1000
    # Tessellation of the unit sphere is stretched 2x here: allow 1e-2 on the normal.
    np.testing.assert_allclose(res.passes["normal"][inner], n[inner], atol=1e-2)
    L = np.maximum(n @ sun, 0.0)
    np.testing.assert_allclose(res.passes["band"][inner] * TAU, L[inner], atol=1e-2)


@pytest.mark.parametrize("kw", [dict(radius=0.1), dict(radius=0.5)], ids=["r0.1", "r0.5"])
def test_point_light_radius_keeps_irradiance(kw):
    """A spherical light of uniform radiance gives a facing point the irradiance of a point light,
    E = P / (4 pi d^2) (shadows off, the light entirely above the plane)."""
    scene = dark_scene()
    positions, triangles, _, _ = plane(20.0)
    add_object(scene, positions, triangles)
    scene.add_light("point", position=(0.7, -0.4, 2.0), energy=120.0, **kw)
    set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
    band = celbound.render(scene, analytic_settings(PLANE_W, PLANE_H, quantizer="tau", tau=TAU)).passes[
        "band"
    ]
    L, _ = _analytic_plane_L("point", _plane_world_xy())
    # Directly under the light the formula is exact for a sphere; far off-axis a sphere light differs from a
    # point by O((r/d)^2) of the cosine: compare within 2 % there.
    np.testing.assert_allclose(band * TAU, L, atol=TAU + 0.02 * L.max())


def test_sun_angle_does_not_change_unshadowed_irradiance():
    def render(angle):
        scene = dark_scene()
        positions, triangles, _, _ = plane(20.0)
        add_object(scene, positions, triangles)
        scene.add_light("sun", direction=tuple(normalize((0.3, -0.4, -1.0))), energy=2.5, angle=angle)
        set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
        return celbound.render(scene, analytic_settings(32, 32, quantizer="tau", tau=TAU)).passes["band"]

    np.testing.assert_array_equal(render(0.2), render(0.0))


def test_bounce_scales_with_the_albedo_of_what_it_hits():
    """Same seed, same rays: a floor of albedo 0.5 gives the wall exactly half the indirect light."""
    white = _bounce_scene_render(1, samples=16)
    grey = _bounce_scene_render(1, samples=16, floor_color=(0.5, 0.5, 0.5))
    wall = white.passes["object"] == 2
    L_white, L_grey = white.passes["band"][wall] * TAU, grey.passes["band"][wall] * TAU
    assert L_white.mean() > 0.25
    np.testing.assert_allclose(L_grey, 0.5 * L_white, atol=TAU + 1e-6)


def test_bounce_carries_direct_light_only_and_misses_add_nothing():
    """L_indirect averages albedo * L_direct at the hits: a floor lit only by the world (ambient) gives the
    wall nothing more than its own ambient, and rays that miss (no floor) add 0, not the world."""
    for kw in (dict(sun=False, world=0.25), dict(sun=True, world=0.25, floor=False)):
        zero = _bounce_scene_render(0, **kw)
        one = _bounce_scene_render(1, **kw)
        wall = zero.passes["object"] == 2
        assert wall.sum() > 500
        np.testing.assert_array_equal(one.passes["band"][wall], zero.passes["band"][wall], err_msg=str(kw))
        L = zero.passes["band"][wall] * TAU
        assert np.all((L <= 0.25 + 1e-6) & (L > 0.25 - TAU - 1e-6)), str(kw)


@pytest.mark.parametrize(
    "shape, size_y", [("square", None), ("rectangle", 0.01), ("disk", None), ("ellipse", 0.01)]
)
@pytest.mark.parametrize("axis", [(0.2, 0.0, -1.0), (1.0, 0.0, -0.25)], ids=["down", "tilted"])
def test_small_area_light_is_one_sided_cosine_emitter(shape, size_y, axis):
    """E = P cos(theta_light) / (pi d^2) from the light's centre, 0 behind it (Blender shapes, small size):
    the exact polygon term differs from this far-field formula by O((size / d)^2), 1e-4 relative here."""
    pos, P = np.array([0.3, 0.2, 1.5]), 60.0
    axis = normalize(axis)
    scene = dark_scene()
    positions, triangles, _, _ = plane(20.0)
    add_object(scene, positions, triangles)
    scene.add_light(
        "area", position=tuple(pos), direction=tuple(axis), energy=P, size=0.02, size_y=size_y, shape=shape
    )
    set_ortho_camera(scene, TOP_DOWN, PLANE_ORTHO)
    band = celbound.render(scene, analytic_settings(PLANE_W, PLANE_H, quantizer="tau", tau=TAU)).passes[
        "band"
    ]
    p = _plane_world_xy()
    to_light = pos - p
    d2 = np.einsum("...i,...i", to_light, to_light)
    d = np.sqrt(d2)
    cos_l = np.einsum("...i,i", -to_light, axis) / d
    L = P * np.maximum(cos_l, 0.0) / (math.pi * d2) * np.maximum(to_light[..., 2] / d, 0.0) / math.pi
    robust = np.abs(cos_l) > 0.02  # away from the light's own plane, where its size matters
    if axis[0] > 0.5:
        assert (robust & (cos_l < 0)).sum() > 1000, "test set-up: part of the plane is behind the light"
    err = band * TAU - L
    slack = 1e-4 + 1e-4 * L
    bad = robust & ((err > slack) | (err < -TAU - slack))
    assert not bad.any(), (bad.sum(), err[robust].min(), err[robust].max())
