"""A spot light's cone follows its object's scale as Cycles' does (an ellipse under a non-uniform scale): the
lit mask of a white plane under a hard-edged spot, Celbound's core against Cycles' render of the same scene
(bpy wheel, direct light only, pixel centres), for an unscaled control, a scaled spot and a scaled, turned
one."""

from __future__ import annotations

import pytest

from .conftest import mask_iou, needs_bpy, run_bpy

pytestmark = needs_bpy

# name: (object scale, rotation about Z)
SPOTS = {
    "unscaled": ((1.0, 1.0, 1.0), 0.0),
    "scaled": ((2.0, 0.7, 1.0), 0.0),
    "scaled_turned": ((0.6, 1.5, 1.3), 0.6),
}


@pytest.mark.parametrize("name", sorted(SPOTS))
def test_scaled_spot_lights_the_mask_cycles_does(tmp_path, name):
    scale, rot_z = SPOTS[name]
    out = run_bpy(
        f"""
scene = new_scene(64, 64)
add_camera(scene, location=(0, 0, 20), target=(0, 0, 0), ortho_scale=12.0)
bpy.ops.mesh.primitive_plane_add(size=12.0)
bpy.context.object.data.materials.append(diffuse_material())
light = bpy.data.lights.new("S", "SPOT")
ob = bpy.data.objects.new("S", light)
scene.collection.objects.link(ob)
light.energy = 1000.0; light.shadow_soft_size = 0.0; light.spot_size = 0.8; light.spot_blend = 0.0
ob.location = (0.3, -0.2, 5.0); ob.rotation_euler = (0.0, 0.0, {rot_z}); ob.scale = {scale!r}
def lit_mask(scale):
    ob.scale = scale
    bpy.context.view_layer.update()
    cb = scene.celbound
    cb.quantizer = "TAU"; cb.tau = 2.0 ** -14; cb.shadows = False; cb.bounces = 0; cb.outline = False
    result, desc = core_render(scene)
    return result.passes["band"] > 0
celbound_lit = lit_mask({scale!r})
round_lit = lit_mask((1.0, 1.0, 1.0))
ob.scale = {scale!r}
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 4; c.use_denoising = False
c.max_bounces = 0; c.diffuse_bounces = 0; c.glossy_bounces = 0; c.transmission_bounces = 0
c.transparent_max_bounces = 0; c.volume_bounces = 0; c.light_sampling_threshold = 0.0
c.filter_width = 0.01; c.pixel_filter_type = "BOX"
render_exr(scene, "cycles.exr")
cycles_lit = read_image("cycles.exr")[..., :3].mean(-1) > 1e-4
out["masks"] = [celbound_lit.tolist(), round_lit.tolist(), cycles_lit.tolist()]
""",
        tmp_path,
        timeout=600,
    )
    celbound_lit, round_lit, cycles_lit = out["masks"]
    iou = mask_iou(celbound_lit, cycles_lit)
    print(name, "IoU", iou, "against the round cone", mask_iou(round_lit, cycles_lit))
    assert iou >= 0.9, (name, iou)
    if name != "unscaled":  # the scale matters here: the round cone does not match
        assert mask_iou(round_lit, cycles_lit) < 0.8, name


@needs_bpy
def test_a_sheared_spot_or_area_light_is_named_in_the_report(tmp_path):
    """A spot or area light rotated inside a non-uniformly scaled parent has a sheared world matrix: Cycles
    shears its cone or shape, Celbound takes its axes at right angles (a lit pool some 0.6 IoU off Cycles',
    QA); the report names the light. A uniformly scaled parent, or a sheared point light, says nothing."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene)
bpy.ops.mesh.primitive_plane_add(size=8.0)
for kind, scale in (("SPOT", (1, 2, 1)), ("AREA", (1, 2, 1)), ("SPOT", (2, 2, 2)), ("POINT", (1, 2, 1))):
    rig = bpy.data.objects.new(f"Rig{kind}{scale[0]}", None); scene.collection.objects.link(rig)
    rig.scale = scale; rig.rotation_euler = (0.0, 0.0, 0.7)
    light = bpy.data.objects.new(f"{kind}{scale[0]}", bpy.data.lights.new(kind, kind))
    scene.collection.objects.link(light); light.parent = rig
    light.location = (0.0, 0.0, 3.0); light.rotation_euler = (0.4, 0.0, 0.0)
out["warnings"] = list(export(scene)[0].warnings)
""",
        tmp_path,
    )
    sheared = [w for w in out["warnings"] if "sheared" in w]
    assert len(sheared) == 2, out["warnings"]
    assert any("SPOT1" in w and "spot cone" in w for w in sheared), sheared
    assert any("AREA1" in w and "shape" in w for w in sheared), sheared
