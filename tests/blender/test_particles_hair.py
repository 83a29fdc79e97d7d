"""Particles and hair (docs/guide.md, "Particles and hair"), bpy wheel (Blender 4.5): an emitter plane whose
Show Emitter is off for renders is not drawn, its instanced particles are (the object mask matches Cycles'
by IoU >= 0.9, film transparent); particle hair (Path) and a Curves object are not drawn, and the render
report says so once. A Curves object whose geometry nodes turn its curves into tubes (Curve to Mesh: toon
hair) is drawn as that mesh, and the report does not call it undrawn hair."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_hidden_emitter_and_hair_warning(tmp_path):
    out = run_bpy(
        """
scene = new_scene(96, 64)
scene.render.film_transparent = True
bpy.ops.mesh.primitive_ico_sphere_add(radius=0.15, subdivisions=2, location=(0, 0, -20))
dot = bpy.context.object
bpy.ops.mesh.primitive_plane_add(size=4.0)
emitter = bpy.context.object
emitter.modifiers.new("P", "PARTICLE_SYSTEM")
ps = emitter.particle_systems[0].settings
ps.count = 40; ps.frame_start = ps.frame_end = 1; ps.lifetime = 1000; ps.physics_type = "NO"
ps.render_type = "OBJECT"; ps.instance_object = dot; ps.particle_size = 1.0; ps.emit_from = "FACE"
emitter.show_instancer_for_render = False
bpy.ops.mesh.primitive_plane_add(size=1.0, location=(3.0, 3.0, 0.0))
furry = bpy.context.object
furry.modifiers.new("H", "PARTICLE_SYSTEM")
hs = furry.particle_systems[0].settings; hs.type = "HAIR"; hs.count = 10
fur = bpy.data.hair_curves.new("Fur"); fur.add_curves([4, 4])
scene.collection.objects.link(bpy.data.objects.new("Fur", fur))
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 5.0
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, 0.0, 6.0)
scene.frame_set(1)
dot.hide_render = True  # the template object itself is not rendered (Cycles agrees)
result, desc = core_render(scene)
out["names"] = sorted(i.name for i in desc.instances if "/" not in i.name)
out["particles"] = sum(i.name.startswith("Plane/") for i in desc.instances)
mask = result.image[..., 3] > 0.5
out["celbound"] = mask.tolist()
render_exr(scene, "celbound.exr")
out["warnings"] = cb_engine.last_info["warnings"]
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 4; c.use_denoising = False; c.max_bounces = 0
c.filter_width = 0.01; c.pixel_filter_type = "BOX"
render_exr(scene, "cycles.exr")
out["cycles"] = (read_image("cycles.exr")[..., 3] > 0.5).tolist()
""",
        tmp_path,
        timeout=600,
    )
    mask, ref = np.array(out["celbound"]), np.array(out["cycles"])
    iou = float((mask & ref).sum() / max(1, (mask | ref).sum()))
    print("particles mask IoU vs Cycles:", iou, int(mask.sum()), int(ref.sum()), out["names"])
    assert "Plane" not in out["names"] and out["particles"] == 40, out["names"]  # the hidden emitter
    assert 30 < mask.sum() < 0.5 * mask.size and iou >= 0.9, iou
    hair = [w for w in out["warnings"] if "hair is not drawn" in w]
    assert len(hair) == 1 and "Plane.001" in hair[0] and "'Fur'" in hair[0], out["warnings"]


@needs_bpy
def test_curves_turned_into_a_mesh_are_drawn_without_hair_warning(tmp_path):
    out = run_bpy(
        """
scene = new_scene(64, 48)
hc = bpy.data.hair_curves.new("Strands"); hc.add_curves([4] * 4)
for i, cv in enumerate(hc.curves):
    for j, p in enumerate(cv.points):
        p.position = (i * 0.5 - 0.75, 0.0, j * 0.5)
tubes = bpy.data.objects.new("Tubes", hc); scene.collection.objects.link(tubes)
ng = bpy.data.node_groups.new("ToTubes", "GeometryNodeTree")
ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
gi, go = ng.nodes.new("NodeGroupInput"), ng.nodes.new("NodeGroupOutput")
c2m, circle = ng.nodes.new("GeometryNodeCurveToMesh"), ng.nodes.new("GeometryNodeCurvePrimitiveCircle")
circle.inputs["Radius"].default_value = 0.1
ng.links.new(gi.outputs[0], c2m.inputs["Curve"]); ng.links.new(circle.outputs["Curve"], c2m.inputs["Profile Curve"])
ng.links.new(c2m.outputs[0], go.inputs[0])
tubes.modifiers.new("GN", "NODES").node_group = ng
fur = bpy.data.hair_curves.new("Fur"); fur.add_curves([4, 4])
scene.collection.objects.link(bpy.data.objects.new("Fur", fur))
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
add_camera(scene, location=(0.0, -6.0, 1.0), target=(0.0, 0.0, 0.75))
scene.render.film_transparent = True
render_exr(scene, "celbound.exr")
out["warnings"] = cb_engine.last_info["warnings"]
out["drawn"] = int((read_image("celbound.exr")[..., 3] > 0.5).sum())
out["triangles"] = int(cb_engine.last_stats["triangles_instanced"])
""",
        tmp_path,
    )
    assert out["triangles"] > 0 and out["drawn"] > 50, out
    hair = [w for w in out["warnings"] if "hair is not drawn" in w]
    assert len(hair) == 1 and "'Fur'" in hair[0] and "Tubes" not in hair[0], out["warnings"]
