"""Light node trees (docs/guide.md, "Light nodes"), bpy wheel (Blender 4.5) against Cycles: a sun straight down
on a white diffuse plane whose node tree's Emission node has Strength 2 and Color (1, 0.5, 0.25). The export
multiplies power and colour by them, and the core's lighting value L = E·cos/π equals the luminance of Cycles'
pixel within 1%, the lit band's colour/(R+G+B) Cycles' within 0.01."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_light_emission_node_matches_cycles(tmp_path):
    out = run_bpy(
        """
scene = new_scene(32, 32)
white = diffuse_material("White")
bpy.ops.mesh.primitive_plane_add(size=8.0); bpy.context.object.data.materials.append(white)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 1.5; light.angle = 0.0
light.use_nodes = True
em = next(n for n in light.node_tree.nodes if n.type == "EMISSION")
em.inputs["Strength"].default_value = 2.0; em.inputs["Color"].default_value = (1.0, 0.5, 0.25, 1.0)
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 2.0
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, 0.0, 5.0)
cb = scene.celbound; cb.bands = 2; cb.bounces = 0; cb.outline = False
import celbound
desc, core_scene, settings, frame = export(scene)
settings.lighting_pass = True
result = celbound.render(core_scene, settings)
li = desc.lights[0]
out["energy"], out["color"] = li.energy, li.color
out["L"] = float(np.median(result.passes["lighting"]))
out["rgb"] = np.median(result.image[..., :3].reshape(-1, 3), axis=0).tolist()
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 16; c.use_denoising = False; c.max_bounces = 0
render_exr(scene, "cycles.exr")
out["cycles"] = np.median(read_image("cycles.exr")[..., :3].reshape(-1, 3), axis=0).tolist()
""",
        tmp_path,
        timeout=600,
    )
    print(out)
    assert abs(out["energy"] - 3.0) < 1e-6 and np.allclose(out["color"], (1.0, 0.5, 0.25))
    cy = np.array(out["cycles"])
    luminance = 0.2126 * cy[0] + 0.7152 * cy[1] + 0.0722 * cy[2]
    assert abs(out["L"] / luminance - 1.0) < 0.01, (out["L"], luminance)
    ratio = lambda c: np.asarray(c) / np.sum(c)  # noqa: E731
    assert np.abs(ratio(out["rgb"]) - ratio(cy)).max() < 0.01, out


@needs_bpy
def test_light_trees_beyond_one_emission_node_match_cycles(tmp_path):
    """A light node tree whose Light Output's Surface is unlinked emits nothing in Cycles, one with an Add
    Shader of two Emission nodes (Strength 1 and 0.5, one orange) emits their sum; Celbound's lighting value
    follows Cycles' luminance within 2% in each (it used to light them at full power, silently), and the
    report names what it cannot follow: an unlinked output and a Blackbody on an Emission's Color."""
    out = run_bpy(
        """
import celbound
scene = new_scene(32, 32)
bpy.ops.mesh.primitive_plane_add(size=8.0); bpy.context.object.data.materials.append(diffuse_material())
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 2.0; light.angle = 0.0
light.use_nodes = True
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 2.0
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, 0.0, 5.0)
cb = scene.celbound; cb.bands = 2; cb.bounces = 0; cb.outline = False
nt = light.node_tree
em, output = nt.nodes["Emission"], nt.nodes["Light Output"]

def measure(tag):
    desc, core_scene, settings, frame = export(scene)
    settings.lighting_pass = True
    result = celbound.render(core_scene, settings)
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"; c.samples = 4; c.use_denoising = False; c.max_bounces = 0
    render_exr(scene, f"cycles_{tag}.exr")
    scene.render.engine = "CELBOUND"
    cy = np.median(read_image(f"cycles_{tag}.exr")[..., :3].reshape(-1, 3), axis=0)
    out[tag] = dict(
        L=float(np.median(result.passes["lighting"])),
        cycles=float(0.2126 * cy[0] + 0.7152 * cy[1] + 0.0722 * cy[2]),
        energy=desc.lights[0].energy if desc.lights else None,
        warnings=desc.warnings,
    )

for link in list(nt.links):
    nt.links.remove(link)
measure("unlinked")
em2 = nt.nodes.new("ShaderNodeEmission")
em2.inputs["Strength"].default_value = 0.5; em2.inputs["Color"].default_value = (1.0, 0.5, 0.2, 1.0)
add = nt.nodes.new("ShaderNodeAddShader")
nt.links.new(em.outputs[0], add.inputs[0]); nt.links.new(em2.outputs[0], add.inputs[1])
nt.links.new(add.outputs[0], output.inputs["Surface"])
measure("added")
bb = nt.nodes.new("ShaderNodeBlackbody")
nt.links.new(bb.outputs[0], em2.inputs["Color"])
out["blackbody"] = export(scene)[0].warnings
""",
        tmp_path,
        timeout=600,
    )
    print(out)
    unlinked, added = out["unlinked"], out["added"]
    assert unlinked["cycles"] < 1e-6 and unlinked["L"] < 1e-6 and unlinked["energy"] == 0.0, unlinked
    assert any("nothing is linked to its Light Output" in w for w in unlinked["warnings"]), unlinked
    assert added["cycles"] > 0.5 and abs(added["L"] / added["cycles"] - 1.0) < 0.02, added
    assert not added["warnings"], added
    assert any("'Emission.001' Color from 'Blackbody' is not followed" in w for w in out["blackbody"]), out


@needs_bpy
def test_light_trees_through_reroutes_and_groups(tmp_path):
    """An Emission node reached through a Reroute counts as if linked directly (a Mix Shader's factor weighs
    its branches); a node group is not followed: the light keeps its own power and colour, and says so
    (before, a Reroute or a group in the way switched the light off and called that Cycles' behaviour)."""
    out = run_bpy(
        """
from celbound_blender.export.light import node_emission, node_notes
light = bpy.data.lights.new("L", "POINT"); light.use_nodes = True
nt = light.node_tree
em = next(n for n in nt.nodes if n.type == "EMISSION")
em.inputs["Strength"].default_value = 3.0; em.inputs["Color"].default_value = (1.0, 0.5, 0.25, 1.0)
output = next(n for n in nt.nodes if n.type == "OUTPUT_LIGHT")
reroute = nt.nodes.new("NodeReroute")
nt.links.new(em.outputs[0], reroute.inputs[0]); nt.links.new(reroute.outputs[0], output.inputs["Surface"])
out["reroute"] = [node_emission(light)[0], list(node_emission(light)[1]), node_notes(light)]
mix = nt.nodes.new("ShaderNodeMixShader"); mix.inputs[0].default_value = 0.25
nt.links.new(reroute.outputs[0], mix.inputs[2]); nt.links.new(mix.outputs[0], output.inputs["Surface"])
out["mix"] = node_emission(light)[0]
group = bpy.data.node_groups.new("Glow", "ShaderNodeTree")
group.interface.new_socket("Shader", in_out="OUTPUT", socket_type="NodeSocketShader")
node = nt.nodes.new("ShaderNodeGroup"); node.node_tree = group
nt.links.new(node.outputs[0], output.inputs["Surface"])
out["group"] = [node_emission(light)[0], node_notes(light)]
""",
        tmp_path,
    )
    strength, color, notes = out["reroute"]
    assert strength == 3.0 and color == [1.0, 0.5, 0.25] and notes == [], out
    assert abs(out["mix"] - 0.75) < 1e-6, out  # Shader 2's share of the Mix: 0.25 of 3
    strength, notes = out["group"]
    assert strength == 1.0 and len(notes) == 1 and "'Glow'" in notes[0] and "not followed" in notes[0], out


@needs_bpy
def test_a_negative_emission_strength_skips_the_light_with_a_report(tmp_path):
    """A light whose Emission node's Strength is negative subtracts light in Cycles; Celbound's lights only
    add light, so it is skipped and named, as a light of negative power is (it was dropped silently)."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene)
bpy.ops.mesh.primitive_plane_add(size=4.0)
for name, strength in (("Kept", 1.0), ("Negative", -2.0)):
    light = bpy.data.lights.new(name, "POINT"); light.energy = 100.0; light.use_nodes = True
    emission = next(n for n in light.node_tree.nodes if n.type == "EMISSION")
    emission.inputs["Strength"].default_value = strength
    ob = bpy.data.objects.new(name, light); scene.collection.objects.link(ob); ob.location = (0.0, 0.0, 2.0)
desc = export(scene)[0]
out["lights"] = [round(l.energy, 3) for l in desc.lights]
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    assert out["lights"] == [100.0], out
    assert any("Negative" in w and "-2" in w and "negative" in w for w in out["warnings"]), out["warnings"]


@needs_bpy
def test_a_light_falloff_quadratic_output_counts_as_its_strength(tmp_path):
    """A Light Falloff's Quadratic output (Smooth 0) into the Emission Strength is its Strength: Cycles
    renders it as the Strength set on the Emission node itself; its Linear output is not followed (named)."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene, location=(0.0, 0.0, 6.0), target=(0.0, 0.0, 0.0))
bpy.ops.mesh.primitive_plane_add(size=6.0)
light = bpy.data.lights.new("Lamp", "POINT"); light.energy = 100.0; light.shadow_soft_size = 0.0
light.use_nodes = True
ob = bpy.data.objects.new("Lamp", light); scene.collection.objects.link(ob); ob.location = (0.5, 0.0, 2.0)
nt = light.node_tree
emission = next(n for n in nt.nodes if n.type == "EMISSION")
falloff = nt.nodes.new("ShaderNodeLightFalloff"); falloff.inputs["Strength"].default_value = 2.0
scene.render.engine = "CYCLES"; scene.cycles.samples = 16; scene.cycles.use_denoising = False
means = {}
for how in ("direct", "Quadratic", "Linear"):
    for link in list(emission.inputs["Strength"].links):
        nt.links.remove(link)
    if how == "direct":
        emission.inputs["Strength"].default_value = 2.0
    else:
        emission.inputs["Strength"].default_value = 1.0
        nt.links.new(falloff.outputs[how], emission.inputs["Strength"])
    desc = export(scene)[0]
    out[how] = dict(energy=[l.energy for l in desc.lights], warnings=list(desc.warnings))
    render_exr(scene, f"{how}.exr")
    means[how] = float(read_image(f"{how}.exr")[..., :3].mean())
out["cycles_quadratic_vs_direct"] = means["Quadratic"] / means["direct"]
""",
        tmp_path,
        timeout=600,
    )
    assert abs(out["cycles_quadratic_vs_direct"] - 1.0) < 1e-3, out  # (test set-up: as Cycles reads it)
    assert out["Quadratic"]["energy"] == out["direct"]["energy"] == [200.0], out
    assert not any("Falloff" in w for w in out["Quadratic"]["warnings"]), out
    assert any("Falloff" in w and "not followed" in w for w in out["Linear"]["warnings"]), out
