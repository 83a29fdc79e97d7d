"""Scene set-up that every tested Blender version (3.4, 4.5, 5.0) does the same way, for the scripts of the
bpy tests (through bpy_helpers) and of the ``blender -b`` tests (conftest.render_in_blender): it needs bpy
only, not the add-on."""

from __future__ import annotations

import bpy


def set_world_color(scene, color) -> None:
    """The world's colour as the World panel sets it: ``World.color`` up to 4.5 (a new world uses no nodes);
    from 5.0 on a new world comes with a Background node (grey) and always renders through it, so its
    colour is set there too."""
    world = scene.world
    world.color = tuple(color)
    if world.node_tree is not None and bpy.app.version >= (5, 0, 0):
        for node in world.node_tree.nodes:
            if node.type == "BACKGROUND":
                node.inputs["Color"].default_value = (*color, 1.0)


def compositor(scene):
    """(tree, Render Layers node, the socket the composited image comes from) of the scene's compositor,
    switched on: 3.x-4.x ``scene.use_nodes`` / ``scene.node_tree`` with its Composite node; 5.0 a
    ``CompositorNodeTree`` group set as ``scene.compositing_node_group``, whose Group Output is the image."""
    if bpy.app.version < (5, 0, 0):
        scene.use_nodes = True
        tree = scene.node_tree
        return tree, tree.nodes["Render Layers"], tree.nodes["Composite"].inputs["Image"]
    tree = scene.compositing_node_group
    if tree is None:
        tree = bpy.data.node_groups.new("Compositing", "CompositorNodeTree")
        tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
        layers = tree.nodes.new("CompositorNodeRLayers")
        output = tree.nodes.new("NodeGroupOutput")
        tree.links.new(layers.outputs["Image"], output.inputs["Image"])
        scene.compositing_node_group = tree
    scene.render.use_compositing = True
    layers = next(n for n in tree.nodes if n.type == "R_LAYERS")
    output = next(n for n in tree.nodes if n.type == "GROUP_OUTPUT")
    return tree, layers, output.inputs["Image"]
