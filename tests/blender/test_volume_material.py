"""A material with only a Volume shader (Principled Volume into the Material Output's Volume, nothing in
Surface): the artist's fog box around a scene. Cycles renders no surface for it (only the fog inside), so
the objects in the box stay visible and lit. Celbound does not render volumes; the box's surface must be
transparent to camera and shadow rays, instead of an opaque black box that hides the scene and shades it:
an object whose every material is such is left out (the report names it; no geometry in the way of the
pruning's proofs), and such a material on a slot beside surfaces is alpha 0, clipped, with a warning (bpy wheel, Blender 4.5; Debian's ``blender -b``, 3.4). A
material with a Surface and a Volume (glass with absorption inside) renders its surface, and the report
says that its volume is not rendered."""

from __future__ import annotations

import numpy as np

from .conftest import needs_blender, needs_bpy, render_in_blender, run_bpy

SCENE = """
scene.render.resolution_x, scene.render.resolution_y = 64, 48
def flat(name, rgb):
    m = bpy.data.materials.new(name); m.use_nodes = True
    next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED").inputs["Base Color"].default_value = (*rgb, 1)
    return m
bpy.ops.mesh.primitive_plane_add(size=6.0); bpy.context.object.data.materials.append(flat("Floor", (0.8, 0.8, 0.8)))
bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, 0.5)); bpy.context.object.data.materials.append(flat("Red", (0.8, 0.1, 0.1)))
bpy.ops.mesh.primitive_cube_add(size=4.0, location=(0.0, 0.0, 1.0)); fog = bpy.context.object; fog.name = "FogBox"
vm = bpy.data.materials.new("Fog"); vm.use_nodes = True
for n in list(vm.node_tree.nodes):
    if n.type != "OUTPUT_MATERIAL":
        vm.node_tree.nodes.remove(n)
out_node = next(n for n in vm.node_tree.nodes if n.type == "OUTPUT_MATERIAL")
pv = vm.node_tree.nodes.new("ShaderNodeVolumePrincipled"); pv.inputs["Density"].default_value = 0.05
vm.node_tree.links.new(pv.outputs[0], out_node.inputs["Volume"])
fog.data.materials.append(vm)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
lo = bpy.data.objects.new("Sun", light); scene.collection.objects.link(lo); lo.rotation_euler = (0.6, 0.2, 0.5)
cam = bpy.data.cameras.new("C"); co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co)
scene.camera = co; co.location = (0.0, -6.0, 3.0); co.rotation_euler = (1.1, 0.0, 0.0)
scene.world = bpy.data.worlds.new("W")
set_world_color(scene, (0.05, 0.05, 0.05))
scene.celbound.bounces = 0
"""


@needs_bpy
def test_volume_only_material_is_transparent(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(64, 48)
{SCENE}
desc = export(scene)[0]
out["instances"] = [i.name for i in desc.instances]
out["not_drawn"] = [w for w in desc.warnings if "only a Volume shader" in w]
from celbound_blender.export.material import export_material
fog = export_material(bpy.data.materials["Fog"])  # on an object's slot next to surfaces
out["fog"] = [fog.alpha, fog.alpha_mode, fog.warning]
render_exr(scene, "fog.exr")
out["warnings"] = list(cb_engine.last_info.get("warnings", []))
with_fog = read_image("fog.exr")
scene.objects["FogBox"].hide_render = True
render_exr(scene, "nofog.exr")
without = read_image("nofog.exr")
out["centre"] = with_fog[24, 32, :3].tolist()
out["centre_without"] = without[24, 32, :3].tolist()
out["differing"] = int((np.abs(with_fog - without).max(axis=-1) > 0.02).sum())
""",
        tmp_path,
    )
    # The box is left out (no surface, no volume), and said; its material, on a slot beside surfaces, is
    # transparent to every ray.
    assert "FogBox" not in out["instances"] and len(out["instances"]) == 2, out["instances"]
    assert len(out["not_drawn"]) == 1 and "'FogBox'" in out["not_drawn"][0], out["not_drawn"]
    assert any("only a Volume shader" in w for w in out["warnings"]), out["warnings"]
    alpha, mode, warning = out["fog"]
    assert (alpha, mode) == (0.0, "clip"), out["fog"]
    assert "only a Volume shader" in warning and "transparent" in warning, warning
    # The red cube in the middle is seen through the box, lit as without it.
    assert out["centre"][0] > 0.2 and out["centre"][0] > 3 * out["centre"][2], out["centre"]
    assert np.allclose(out["centre"], out["centre_without"], atol=0.02), (
        out["centre"],
        out["centre_without"],
    )
    assert out["differing"] <= 0.01 * 64 * 48, out["differing"]


@needs_bpy
def test_surface_and_volume_material_notes_the_volume(tmp_path):
    out = run_bpy(
        """
mat = principled_material("Tinted", (0.2, 0.5, 0.9))
nt = mat.node_tree
output = next(n for n in nt.nodes if n.type == "OUTPUT_MATERIAL")
absorb = nt.nodes.new("ShaderNodeVolumeAbsorption")
nt.links.new(absorb.outputs[0], output.inputs["Volume"])
from celbound_blender.export.material import export_material
data = export_material(mat)
out["tinted"] = [data.alpha, data.alpha_mode, list(data.base_color), data.warning]
data = export_material(principled_material("Plain", (0.2, 0.5, 0.9)))
out["plain"] = data.warning
""",
        tmp_path,
    )
    alpha, mode, color, warning = out["tinted"]
    assert (alpha, mode) == (1.0, "opaque") and np.allclose(color, (0.2, 0.5, 0.9)), out["tinted"]
    assert warning is not None and "Volume shader is not rendered" in warning, warning
    assert out["plain"] is None, out["plain"]


@needs_blender
def test_volume_only_material_is_transparent_in_blender(tmp_path):
    out = render_in_blender(
        tmp_path,
        SCENE,
        "out['centre'] = px[24, 32, :3].tolist()",
    )
    assert out["centre"][0] > 0.2 and out["centre"][0] > 3 * out["centre"][2], out["centre"]


@needs_bpy
def test_world_volume_is_reported(tmp_path):
    """World fog (a Principled Volume in the World Output's Volume) is not rendered; the report says so, and
    the Background still gives the ambient light."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
bpy.ops.mesh.primitive_plane_add(size=2.0)
add_camera(scene, location=(0.0, -4.0, 2.0), target=(0.0, 0.0, 0.0))
scene.world = bpy.data.worlds.new("Foggy")
scene.world.use_nodes = True
tree = scene.world.node_tree
next(n for n in tree.nodes if n.type == "BACKGROUND").inputs["Color"].default_value = (0.2, 0.3, 0.4, 1.0)
output = next(n for n in tree.nodes if n.type == "OUTPUT_WORLD")
out["plain"] = [w for w in export(scene)[0].warnings if "Foggy" in w]
fog = tree.nodes.new("ShaderNodeVolumePrincipled")
tree.links.new(fog.outputs[0], output.inputs["Volume"])
desc = export(scene)[0]
out["warnings"] = [w for w in desc.warnings if "Foggy" in w]
out["color"] = list(desc.world.color)
""",
        tmp_path,
    )
    assert out["plain"] == [], out
    assert (
        len(out["warnings"]) == 1 and "Volume (fog over the scene) is not rendered" in out["warnings"][0]
    ), out
    assert np.allclose(out["color"], (0.2, 0.3, 0.4), atol=1e-3), out
