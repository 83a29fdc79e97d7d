"""Emission (docs/guide.md, "Emission"), bpy wheel (Blender 4.5): a plane with an Emission shader alone shows
colour × strength as Cycles does (each channel within 1%); a Principled BSDF's "Emission Color" × "Emission
Strength" and a Mix Shader's emission branch (weighted by its factor) become the material's emission; the render
report warns once that emissive meshes do not light others."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

SCENE = """
scene = new_scene(64, 32)
def material(name):
    m = bpy.data.materials.new(name); m.use_nodes = True
    nodes = m.node_tree.nodes
    for nd in list(nodes):
        if nd.type != "OUTPUT_MATERIAL": nodes.remove(nd)
    return m, nodes, m.node_tree.links, next(nd for nd in nodes if nd.type == "OUTPUT_MATERIAL")
glow, nodes, links, out_node = material("Glow")
em = nodes.new("ShaderNodeEmission"); em.inputs["Color"].default_value = (0.8, 0.3, 0.1, 1.0)
em.inputs["Strength"].default_value = 2.0
links.new(em.outputs[0], out_node.inputs["Surface"])
pr, nodes, links, out_node = material("Principled")
p = nodes.new("ShaderNodeBsdfPrincipled"); links.new(p.outputs[0], out_node.inputs["Surface"])
p.inputs["Emission Color"].default_value = (0.1, 0.4, 1.0, 1.0); p.inputs["Emission Strength"].default_value = 1.5
mixed, nodes, links, out_node = material("Mixed")
d = nodes.new("ShaderNodeBsdfDiffuse"); e2 = nodes.new("ShaderNodeEmission"); mx = nodes.new("ShaderNodeMixShader")
e2.inputs["Color"].default_value = (1.0, 1.0, 0.0, 1.0); e2.inputs["Strength"].default_value = 4.0
mx.inputs[0].default_value = 0.25
links.new(d.outputs[0], mx.inputs[1]); links.new(e2.outputs[0], mx.inputs[2]); links.new(mx.outputs[0], out_node.inputs["Surface"])
bpy.ops.mesh.primitive_plane_add(size=2.0, location=(-1.1, 0.0, 0.0)); bpy.context.object.data.materials.append(glow)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(0.8, 0.0, 0.0)); bpy.context.object.data.materials.append(pr)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.3, location=(1.8, 0.0, 0.0)); bpy.context.object.data.materials.append(mixed)
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 4.6
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, 0.0, 5.0)
scene.celbound.bounces = 0; scene.celbound.outline = False
"""


@needs_bpy
def test_emission_matches_cycles_and_warns_once(tmp_path):
    out = run_bpy(
        SCENE
        + """
result, desc = core_render(scene)
mats = {m.name: m for m in desc.materials}
out["glow"] = [mats["Glow"].emission_color, mats["Glow"].emission_strength, mats["Glow"].base_color]
out["principled"] = [mats["Principled"].emission_color, mats["Principled"].emission_strength]
out["mixed"] = [mats["Mixed"].emission_color, mats["Mixed"].emission_strength, mats["Mixed"].base_color]
out["celbound"] = result.image[16, 12, :3].tolist()
render_exr(scene, "celbound.exr")
out["warnings"] = cb_engine.last_info["warnings"]  # what the render reported (engine.report WARNING)
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 4; c.use_denoising = False; c.max_bounces = 0
c.filter_width = 0.01; c.pixel_filter_type = "BOX"
render_exr(scene, "cycles.exr")
out["cycles"] = read_image("cycles.exr")[16, 12, :3].tolist()
""",
        tmp_path,
        timeout=600,
    )
    print(out)
    np.testing.assert_allclose(out["glow"][0], (0.8 * 2, 0.3 * 2, 0.1 * 2), rtol=1e-6)
    assert out["glow"][2] == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(out["principled"][0], (0.15, 0.6, 1.5), rtol=1e-6)
    np.testing.assert_allclose(out["mixed"][0], (1.0, 1.0, 0.0), rtol=1e-6)  # 0.25 × 4 × yellow
    assert out["mixed"][2] != [0.0, 0.0, 0.0]  # the diffuse half keeps its lit bands
    np.testing.assert_allclose(out["celbound"], out["cycles"], rtol=0.01)
    warnings = [m for m in out["warnings"] if "do not light" in m]
    assert len(warnings) == 1 and "Glow" in warnings[0], out["warnings"]
