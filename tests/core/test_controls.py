"""Artist controls of materials, objects and lights (docs/python-api.md, "Artist controls"): each changes the
image where, and only where, its definition says, on small analytic scenes whose lighting is known in
closed form (ambient 0, suns of energy π so that L = Σ max(0, n·l), an orthographic camera looking down -Z
so that the direction to the eye is +Z)."""

from __future__ import annotations

import math

import celbound
import numpy as np
import pytest
from celbound import primitives as prim

from .scenes import (
    TOP_DOWN,
    add_object,
    analytic_settings,
    dark_scene,
    normalize,
    plane,
    set_ortho_camera,
    uv_sphere,
)
from .test_pruning import assert_identical, render

BASE = (0.8, 0.4, 0.2)
SHADE = (0.2, 0.1, 0.4)
SUN = normalize((0.5, 0.2, 1.0))  # towards the sun
MARGIN = 1e-3  # analytic values within this of a decision boundary are not asserted (float rounding)


def sphere_scene(material: dict | None = None, suns=(SUN,), ground: dict | None = None, occluder=False):
    """A unit sphere at the origin (and optionally a ground plane of its own material at z = -1.2, and a plate
    that blocks the sun from the whole sphere but lies outside the view)."""
    scene = dark_scene()
    mat = scene.add_material(base_color=BASE, shade_color=SHADE, **(material or {}))
    sp, st, sn = uv_sphere(1.0, n_lon=128, n_lat=64)
    add_object(scene, sp, st, normals=sn, materials=[mat])
    if ground is not None:
        g = scene.add_material(
            base_color=(0.5, 0.5, 0.5), shade_color=(0.1, 0.1, 0.1), **ground.get("material", {})
        )
        gp, gt = plane(6.0, z=-1.2)[:2]
        mesh = scene.add_mesh(gp, gt)
        scene.add_instance(mesh, materials=[g])
    if occluder:
        # A plate across the sun direction, 8 units away: it shadows the whole sphere, out of the view.
        u = normalize(np.cross(SUN, (0.0, 1.0, 0.0)))
        v = np.cross(SUN, u)
        c = 8.0 * np.asarray(SUN)
        corners = [c + 1.5 * (a * u + b * v) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        mesh = scene.add_mesh(np.array(corners), np.array([(0, 1, 2), (0, 2, 3)]))
        plate = scene.add_material(base_color=(0.1, 0.1, 0.1))
        scene.add_instance(mesh, materials=[plate], **(occluder if isinstance(occluder, dict) else {}))
    for d in suns:
        scene.add_light("sun", direction=-np.asarray(d), energy=math.pi)
    set_ortho_camera(scene, TOP_DOWN, 2.4)
    return scene


def settings(**kw):
    return analytic_settings(96, 96, **kw)


def sphere_pixels(res):
    """Mask of sphere pixels (object 0) and their unit normals in float64."""
    mask = res.passes["object"] == 0
    return mask, res.passes["normal"].astype(np.float64)


def colour_is(res, colour):
    return np.all(np.abs(res.image[..., :3] - np.asarray(colour, np.float32)) <= 1e-6, axis=-1)


def lit(n, d=SUN):
    return np.maximum(0.0, n @ np.asarray(d))


def test_softness_ramps_only_near_band_edges():
    s = 0.2
    hard = celbound.render(sphere_scene(), settings())
    soft = celbound.render(sphere_scene({"softness": s}), settings())
    mask, n = sphere_pixels(soft)
    L = lit(n)
    np.testing.assert_array_equal(hard.passes["band"], soft.passes["band"])  # bands are the same
    away = mask & (np.abs(L - 0.5) > s / 2 + MARGIN)
    np.testing.assert_array_equal(hard.image[away], soft.image[away])
    ramp = mask & (np.abs(L - 0.5) < s / 2 - MARGIN)
    assert ramp.sum() > 100
    # The colour is mix(shade, base, smoothstep) of the position in the ramp.
    x = (L[ramp] - (0.5 - s / 2)) / s
    value = x * x * (3 - 2 * x)
    expected = np.asarray(SHADE) + (np.asarray(BASE) - np.asarray(SHADE)) * value[:, None]
    np.testing.assert_allclose(soft.image[ramp][:, :3], expected, atol=2e-3)
    assert not (colour_is(soft, BASE) | colour_is(soft, SHADE))[ramp].any()


def specular_expected(n, size, threshold):
    h = normalize(np.asarray(SUN) + np.array([0.0, 0.0, 1.0]))
    nh = n @ h
    L = lit(n)
    return nh - math.cos(size), L - threshold


@pytest.mark.parametrize("threshold", [0.0, 0.9])
def test_specular_band_where_the_half_vector_meets_the_normal(threshold):
    size = 0.35
    plain = celbound.render(sphere_scene(), settings())
    res = celbound.render(
        sphere_scene({"specular_size": size, "specular_threshold": threshold, "specular_color": (1, 1, 0.5)}),
        settings(),
    )
    mask, n = sphere_pixels(res)
    angle_margin, light_margin = specular_expected(n, size, threshold)
    inside = mask & (angle_margin > MARGIN) & (light_margin > MARGIN)
    outside = mask & ((angle_margin < -MARGIN) | (light_margin < -MARGIN))
    assert inside.sum() > 20
    assert colour_is(res, (1, 1, 0.5))[inside].all()
    np.testing.assert_array_equal(res.image[outside], plain.image[outside])
    if threshold > 0.0:  # the threshold cuts the highlight down
        assert inside.sum() < (mask & (angle_margin > MARGIN)).sum()


def test_specular_needs_the_light_unshadowed_and_shadow_controls_restore_it():
    spec = {"specular_size": 0.35, "specular_color": (1, 1, 0.5)}
    cfg = settings(shadows=True)
    yellow = lambda scene: int(colour_is(celbound.render(scene, cfg), (1, 1, 0.5)).sum())  # noqa: E731
    free = yellow(sphere_scene(spec))
    assert free > 20
    assert yellow(sphere_scene(spec, occluder=True)) == 0  # the plate shadows the sun: no highlight
    assert yellow(sphere_scene({**spec, "receives_shadows": False}, occluder=True)) == free
    assert yellow(sphere_scene(spec, occluder={"casts_shadows": False})) == free


def test_light_that_casts_no_shadows():
    scene = sphere_scene(occluder=True)
    shadowed = celbound.render(scene, settings(shadows=True))
    mask = shadowed.passes["object"] == 0
    assert (shadowed.passes["band"][mask] == 0).all()
    # The same, but the sun casts no shadows: as with shadows off.
    scene2 = sphere_scene(occluder=True, suns=())
    scene2.add_light("sun", direction=-np.asarray(SUN), energy=math.pi, cast_shadows=False)
    free = celbound.render(scene2, settings(shadows=True))
    unshadowed = celbound.render(sphere_scene(occluder=True), settings(shadows=False))
    np.testing.assert_array_equal(free.image, unshadowed.image)
    assert free.stats["rays_shadow"] == 0


def test_rim_band_by_view_angle_and_facing_the_light():
    width = 0.3
    plain = celbound.render(sphere_scene(), settings())
    for facing in (False, True):
        res = celbound.render(
            sphere_scene({"rim_width": width, "rim_color": (0, 1, 1), "rim_facing_light": facing}), settings()
        )
        mask, n = sphere_pixels(res)
        nv = n[..., 2]
        faces = n @ np.asarray(SUN)
        want = mask & (nv < width - MARGIN)
        if facing:
            want &= faces > MARGIN
        not_rim = mask & ((nv > width + MARGIN) | ((faces < -MARGIN) if facing else False))
        assert want.sum() > 50
        assert colour_is(res, (0, 1, 1))[want].all()
        np.testing.assert_array_equal(res.image[not_rim], plain.image[not_rim])


def test_emission_adds_to_its_material_only():
    ground = {"material": {}}
    plain = celbound.render(sphere_scene(ground=ground), settings())
    res = celbound.render(
        sphere_scene({"emission_color": (0.2, 0.5, 1.0), "emission_strength": 0.5}, ground=ground), settings()
    )
    mask = plain.passes["object"] == 0
    added = res.image[mask][:, :3] - plain.image[mask][:, :3]
    np.testing.assert_allclose(added, np.broadcast_to([0.1, 0.25, 0.5], added.shape), atol=1e-6)
    np.testing.assert_array_equal(res.image[~mask], plain.image[~mask])


def test_ground_that_receives_no_shadows():
    on = celbound.render(sphere_scene(ground={"material": {}}), settings(shadows=True))
    off = celbound.render(
        sphere_scene(ground={"material": {"receives_shadows": False}}), settings(shadows=True)
    )
    ground = on.passes["object"] == 1
    # The ground faces the sun everywhere (n·l = 0.89 > 0.5): only the sphere's shadow is band 0.
    assert (on.passes["band"][ground] == 0).sum() > 50
    assert (off.passes["band"][ground] == 1).all()
    sphere = on.passes["object"] == 0
    np.testing.assert_array_equal(on.image[sphere], off.image[sphere])


def test_object_that_casts_no_shadows_is_still_seen():
    def scene(casts):
        s = dark_scene()
        g = s.add_material(base_color=(0.5, 0.5, 0.5), shade_color=(0.1, 0.1, 0.1))
        s.add_instance(s.add_mesh(*plane(6.0, z=-1.2)[:2]), materials=[g])
        sp, st, sn = uv_sphere(0.4, n_lon=32, n_lat=16)
        s.add_instance(s.add_mesh(sp, st, normals=sn), object_id=7, materials=[g], casts_shadows=casts)
        s.add_light("sun", direction=-np.asarray(SUN), energy=math.pi)
        set_ortho_camera(s, TOP_DOWN, 2.4)
        return s

    on = celbound.render(scene(True), settings(shadows=True))
    off = celbound.render(scene(False), settings(shadows=True))
    ground = on.passes["object"] == 0
    np.testing.assert_array_equal(on.passes["object"], off.passes["object"])  # it is still seen
    sphere = on.passes["object"] == 7
    np.testing.assert_array_equal(on.image[sphere], off.image[sphere])
    assert (on.passes["band"][ground] == 0).sum() > 50  # its shadow on the ground
    assert (off.passes["band"][ground] == 1).all()  # gone


def test_per_light_bands_stack_where_lights_overlap():
    a, b = normalize((0.6, 0.0, 1.0)), normalize((-0.6, 0.0, 1.0))
    summed = celbound.render(sphere_scene(suns=(a, b)), settings(pruning="exact"))
    stacked = celbound.render(sphere_scene(suns=(a, b)), settings(pruning="exact", per_light_bands=True))
    assert stacked.stats["pruning_suspended"] and not summed.stats["pruning_suspended"]
    mask, n = sphere_pixels(stacked)
    la, lb = lit(n, a), lit(n, b)
    sure = mask & (np.abs(la - 0.5) > MARGIN) & (np.abs(lb - 0.5) > MARGIN) & (np.abs(la + lb - 0.5) > MARGIN)
    count = (la >= 0.5).astype(int) + (lb >= 0.5).astype(int)
    np.testing.assert_array_equal(stacked.passes["band"][sure], count[sure])
    expected = np.asarray(SHADE) + (np.asarray(BASE) - np.asarray(SHADE)) * count[sure][:, None]
    np.testing.assert_allclose(stacked.image[sure][:, :3], expected, atol=1e-6)
    # Summed: one band over both lights (2 bands: 0 or 1), never beyond the lit colour.
    assert summed.passes["band"][mask].max() == 1
    assert (count[sure] == 2).any()  # the overlap exists, and there the stacked colour is brighter


def test_lighting_pass_is_the_unquantized_lighting():
    res = celbound.render(sphere_scene(), settings(pruning="exact", lighting_pass=True))
    assert res.stats["pruning_suspended"]
    mask, n = sphere_pixels(res)
    np.testing.assert_allclose(res.passes["lighting"][mask], lit(n)[mask], atol=2e-5)
    np.testing.assert_array_equal(res.passes["lighting"][~mask], 0.0)
    bands = np.minimum(np.floor(res.passes["lighting"] * 2), 1).astype(np.int32)
    np.testing.assert_array_equal(res.passes["band"][mask], bands[mask])
    assert "lighting" not in celbound.render(sphere_scene(), settings()).passes


@pytest.mark.parametrize(
    "kwargs",
    [
        {"softness": -0.1},
        {"softness": math.nan},
        {"specular_size": 2.0},
        {"rim_width": 1.5},
        {"emission_strength": -1.0},
        {"specular_color": (math.inf, 0, 0)},
    ],
)
def test_bad_control_values_are_refused(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        celbound.Scene().add_material(**kwargs)


def test_band_colors_give_each_band_its_colour():
    scene = celbound.Scene()
    palette = [(0.1, 0.0, 0.3), (0.5, 0.5, 0.5), (1.0, 0.6, 0.2)]
    mat = scene.add_material(thresholds=[0.2, 0.6], band_colors=palette)
    verts, tris, normals = prim.uv_sphere(1.0)
    scene.add_instance(scene.add_mesh(verts, tris, normals=normals), materials=[mat])
    scene.add_light("sun", direction=(0.5, 0.3, -1.0), energy=3.0)
    scene.set_camera(
        prim.look_at(np.array([0.0, 0.0, 5.0]), (0, 0, 0), up=(0, 1, 0)), type="orthographic", ortho_scale=2.4
    )
    r = render(scene, width=48, height=48, bounces=0, outline=False)
    band = r.passes["band"]
    for b, colour in enumerate(palette):
        assert np.count_nonzero(band == b) > 20
        np.testing.assert_allclose(
            r.image[band == b][:, :3], np.broadcast_to(colour, (np.count_nonzero(band == b), 3)), atol=1e-6
        )
    assert_identical(
        render(scene, width=48, height=48, pruning="off"), render(scene, width=48, height=48, pruning="exact")
    )
    for bad in ([(1.0, 0.0, 0.0)], [(1.0, 0.0, float("nan")), (0, 0, 0)], [(-1.0, 0.0, 0.0), (0, 0, 0)]):
        with pytest.raises(ValueError, match="band_colors"):
            scene.add_material(band_colors=bad)
