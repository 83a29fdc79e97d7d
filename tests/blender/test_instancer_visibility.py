"""Ray visibility (Object › Visibility › Ray Visibility): Cycles shows an instance only to the rays both its
object and its instancer are visible to; Diffuse off, which Celbound does not follow, is reported."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_a_collection_instance_hidden_from_the_camera_or_from_shadows_hides_its_instances(tmp_path):
    out = run_bpy(
        """
import bmesh
scene = new_scene(160, 90)
add_camera(scene, location=(0.0, -12.0, 3.0), target=(0.0, 0.0, 0.5))
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.2, 0.5))
src = bpy.data.collections.new("Src"); scene.collection.children.link(src)
me = bpy.data.meshes.new("Box"); bm = bmesh.new(); bmesh.ops.create_cube(bm, size=2.0); bm.to_mesh(me); bm.free()
src.objects.link(bpy.data.objects.new("Box", me))
scene.view_layers[0].layer_collection.children["Src"].exclude = True
for k, x in enumerate((-3.0, 0.0, 3.0)):
    inst = bpy.data.objects.new(f"Inst{k}", None)
    inst.instance_type, inst.instance_collection, inst.location = "COLLECTION", src, (x, 0.0, 0.0)
    scene.collection.objects.link(inst)
bpy.data.objects["Inst1"].visible_camera = False
bpy.data.objects["Inst2"].visible_shadow = False
bpy.ops.mesh.primitive_plane_add(size=30.0, location=(0.0, 0.0, -1.0))
result, desc = core_render(scene)
out["flags"] = {i.name: [i.camera_visible, i.casts_shadows] for i in desc.instances}
objects = result.passes["object"]
out["middle_is_floor"] = int(objects[50, 80]) == int(objects[85, 80])
""",
        tmp_path,
    )
    assert out["flags"]["Inst0/Box"] == [True, True]
    assert out["flags"]["Inst1/Box"] == [False, True]
    assert out["flags"]["Inst2/Box"] == [True, False]
    assert out["middle_is_floor"]


@needs_bpy
def test_diffuse_ray_visibility_off_is_reported(tmp_path):
    out = run_bpy(
        """
scene = new_scene(64, 36)
add_camera(scene, location=(0.0, -8.0, 2.0), target=(0.0, 0.0, 0.0))
bpy.ops.object.light_add(type="SUN")
bpy.ops.mesh.primitive_cube_add(); bpy.context.object.name = "Wall"
bpy.context.object.visible_diffuse = False
bpy.ops.mesh.primitive_plane_add(size=8.0, location=(0.0, 0.0, -1.0))
src = bpy.data.collections.new("Src"); scene.collection.children.link(src)
bpy.ops.mesh.primitive_uv_sphere_add(location=(0.0, 0.0, 4.0)); ball = bpy.context.object
scene.collection.objects.unlink(ball); src.objects.link(ball)
scene.view_layers[0].layer_collection.children["Src"].exclude = True
inst = bpy.data.objects.new("Balls", None)
inst.instance_type, inst.instance_collection = "COLLECTION", src
inst.visible_diffuse = False
scene.collection.objects.link(inst)
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    warnings = " | ".join(out["warnings"])
    assert "Ray Visibility › Diffuse off is not followed ('Balls', 'Wall')" in warnings, warnings
    assert "Plane" not in warnings, warnings
