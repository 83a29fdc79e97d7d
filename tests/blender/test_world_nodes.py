"""The world's node tree as Cycles reads it (docs/guide.md): the Background that the active World Output's
Surface reaches through a Reroute (not another Background lying in the tree), an Emission shader as the world,
a black world where nothing reaches the Surface (unlinked, or a muted Background), a report where the
Surface mixes several shaders (Celbound keeps one world colour), and a node group reported as not followed."""

from __future__ import annotations

import pytest

from .conftest import needs_bpy, run_bpy

BODY = """
from celbound_blender.export import world as W
def fresh():
    scene = new_scene(16, 16)
    scene.world.use_nodes = True
    nt = scene.world.node_tree
    wo = next(n for n in nt.nodes if n.type == "OUTPUT_WORLD")
    for n in list(nt.nodes):
        if n.type != "OUTPUT_WORLD": nt.nodes.remove(n)
    return scene, nt, wo
def background(nt, color, kind="ShaderNodeBackground", strength=1.0):
    bg = nt.nodes.new(kind); bg.inputs["Color"].default_value = (*color, 1.0)
    bg.inputs["Strength"].default_value = strength
    return bg
def world(scene):
    d = W.export_world(bpy.context.evaluated_depsgraph_get().scene_eval)
    return [list(d.color), d.strength, d.warning]
scene, nt, wo = fresh()
background(nt, (0, 1, 0))  # lying in the tree, linked to nothing
rr = nt.nodes.new("NodeReroute")
nt.links.new(background(nt, (1, 0, 0)).outputs[0], rr.inputs[0]); nt.links.new(rr.outputs[0], wo.inputs["Surface"])
out["reroute"] = world(scene)
scene, nt, wo = fresh()
nt.links.new(background(nt, (1, 0, 1), "ShaderNodeEmission", 2.0).outputs[0], wo.inputs["Surface"])
out["emission"] = world(scene)
scene, nt, wo = fresh()
background(nt, (1, 0, 0))
out["unlinked"] = world(scene)
scene, nt, wo = fresh()
bg = background(nt, (1, 0, 0)); bg.mute = True; nt.links.new(bg.outputs[0], wo.inputs["Surface"])
out["muted"] = world(scene)
scene, nt, wo = fresh()
mix = nt.nodes.new("ShaderNodeMixShader"); mix.inputs[0].default_value = 0.8
nt.links.new(background(nt, (1, 0, 0)).outputs[0], mix.inputs[1])
nt.links.new(background(nt, (0, 0, 1)).outputs[0], mix.inputs[2])
nt.links.new(mix.outputs[0], wo.inputs["Surface"])
out["mix"] = world(scene)
scene, nt, wo = fresh()
scene.world.color = (0.3, 0.2, 0.1)
group = bpy.data.node_groups.new("HDRI Ctl", "ShaderNodeTree")
group.interface.new_socket("Shader", in_out="OUTPUT", socket_type="NodeSocketShader")
g_out = group.nodes.new("NodeGroupOutput")
group.links.new(background(group, (0, 1, 0)).outputs[0], g_out.inputs[0])
node = nt.nodes.new("ShaderNodeGroup"); node.node_tree = group
nt.links.new(node.outputs[0], wo.inputs["Surface"])
out["group"] = world(scene)
"""


@needs_bpy
def test_world_surface_is_followed_as_cycles(tmp_path):
    out = run_bpy(BODY, tmp_path)
    assert out["reroute"][:2] == [[1.0, 0.0, 0.0], 1.0] and out["reroute"][2] is None
    assert out["emission"][:2] == [[1.0, 0.0, 1.0], 2.0]
    for case in ("unlinked", "muted"):  # Cycles: a black world that lights nothing
        assert out[case][0] == [0.0, 0.0, 0.0] and "black" in out[case][2], out[case]
    assert out["mix"][0] == [0.0, 0.0, 1.0] and "mixes shaders" in out["mix"][2], out["mix"]
    # A node group is not followed: the world's viewport colour, and the report names the group.
    assert out["group"][0] == pytest.approx([0.3, 0.2, 0.1]) and "'HDRI Ctl'" in out["group"][2], out["group"]
