"""Renders a .blend with Celbound and writes its PruneMap pass as a colour picture through Blender's
compositor (the recipe of docs/guide.md, "Passes and the compositor"): Render Layers' PruneMap → Map Range
(−1…3 to 0…1) → Color Ramp (constant) → Composite. Colours as celbound.bench.figures.prune_picture: dark grey
background, green pruned node, blue refined without rays, yellow shadow rays, red bounce rays.

    blender -b demo.blend --python scripts/screenshots_prune_pass.py -- --output out/prune-pass.png
"""

from __future__ import annotations

import argparse
import os
import sys

import bpy

# linear RGB, as celbound.bench.figures.PRUNE_COLOURS (background first)
RAMP = [
    (0.0, (0.02, 0.02, 0.02)),
    (0.15, (0.05, 0.6, 0.15)),
    (0.35, (0.2, 0.45, 0.95)),
    (0.55, (0.95, 0.8, 0.1)),
    (0.75, (0.85, 0.15, 0.1)),
    (0.95, (0.1, 0.85, 0.85)),
]


def prune_compositor(scene: bpy.types.Scene) -> None:
    scene.use_nodes = True
    tree = scene.node_tree
    tree.nodes.clear()
    layers = tree.nodes.new("CompositorNodeRLayers")
    remap = tree.nodes.new("CompositorNodeMapRange")
    remap.inputs["From Min"].default_value, remap.inputs["From Max"].default_value = -1.0, 4.0
    remap.inputs["To Min"].default_value, remap.inputs["To Max"].default_value = 0.0, 1.0
    ramp = tree.nodes.new("CompositorNodeValToRGB")
    ramp.color_ramp.interpolation = "CONSTANT"
    elements = ramp.color_ramp.elements
    while len(elements) < len(RAMP):
        elements.new(0.5)
    for element, (pos, rgb) in zip(elements, RAMP):
        element.position, element.color = pos, (*rgb, 1.0)
    out = tree.nodes.new("CompositorNodeComposite")
    tree.links.new(layers.outputs["PruneMap"], remap.inputs["Value"])
    tree.links.new(remap.outputs["Value"], ramp.inputs["Fac"])
    tree.links.new(ramp.outputs["Image"], out.inputs["Image"])


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--output", default="out/prune-pass.png")
    p.add_argument("--width", type=int, default=0, help="override the resolution (0: the file's)")
    p.add_argument("--height", type=int, default=0)
    p.add_argument("--no-rays", action="store_true", help="Shadows off and Bounces 0 (nodes prune then)")
    args = p.parse_args(argv)
    scene = bpy.context.scene
    scene.render.engine = "CELBOUND"
    if scene.celbound.pruning == "OFF":
        scene.celbound.pruning = "EXACT"  # the PruneMap pass exists with pruning on
    if args.width and args.height:
        scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
        scene.render.resolution_percentage = 100
    if args.no_rays:
        scene.celbound.shadows, scene.celbound.bounces = False, 0
    scene.view_settings.view_transform = "Standard"
    prune_compositor(scene)
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = os.path.abspath(args.output)
    bpy.ops.render.render(write_still=True)
    print("prune pass: wrote", args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []))
