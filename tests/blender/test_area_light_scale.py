"""A square or disk area light on a non-uniformly scaled object (docs/guide.md, "Object and light
properties"): Cycles stretches it into a rectangle or an ellipse of the scaled sizes, so it lights the floor as
the rectangle or ellipse of those sizes does (a 4 × 0.25 stripe, not a 4 × 4 square). One scaled to no
area (or of size 0) emits nothing, as in Cycles."""

from __future__ import annotations

import pytest

from .conftest import needs_bpy, run_bpy

BODY = """
def lit(shape, scale, size_y=None):
    scene = new_scene(48, 48)
    add_camera(scene, location=(0, 0, 10), target=(0, 0, 0), ortho_scale=6.0)
    bpy.ops.mesh.primitive_plane_add(size=12.0)
    bpy.context.object.data.materials.append(diffuse_material())
    light = bpy.data.lights.new("L", "AREA"); light.energy = 200.0; light.shape = shape; light.size = 1.0
    if size_y is not None:
        light.size = 4.0; light.size_y = size_y
    ob = bpy.data.objects.new("L", light); scene.collection.objects.link(ob)
    ob.location = (0.0, 0.0, 0.6); ob.scale = scale
    cb = scene.celbound
    cb.quantizer = "TAU"; cb.tau = 2.0 ** -14; cb.shadows = False; cb.bounces = 0; cb.outline = False
    result, desc = core_render(scene)
    return result.passes["band"].astype(np.float64) * cb.tau, desc.lights[0].params
for shape, stretched in (("SQUARE", "RECTANGLE"), ("DISK", "ELLIPSE")):
    scaled, params = lit(shape, (4.0, 0.25, 1.0))
    reference, _ = lit(stretched, (1.0, 1.0, 1.0), size_y=0.25)
    out[shape] = {"params": {k: v for k, v in params.items()}, "diff": float(np.abs(scaled - reference).max()),
                  "peak": float(reference.max())}
    uniform, params = lit(shape, (2.0, 2.0, 2.0))
    out[shape + "_uniform"] = params["shape"]
flat, _ = lit("SQUARE", (0.0, 1.0, 1.0))  # scaled to no area: Cycles' light emits nothing
out["flat_peak"] = float(flat.max())
"""


@needs_bpy
def test_a_scaled_square_or_disk_light_is_stretched_as_in_cycles(tmp_path):
    out = run_bpy(BODY, tmp_path)
    for shape, stretched in (("SQUARE", "rectangle"), ("DISK", "ellipse")):
        got = out[shape]
        assert got["params"]["shape"] == stretched, got
        assert got["params"]["size"] == pytest.approx(4.0) and got["params"]["size_y"] == pytest.approx(0.25)
        assert got["diff"] <= 1e-4 * got["peak"], got
        assert out[shape + "_uniform"] == shape.lower()  # a uniform scale keeps the shape
    assert out["flat_peak"] == 0.0
