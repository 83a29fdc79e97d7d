"""The Celbound demo inside Blender: toon figures built from Blender primitives (Suzanne heads on UV-sphere
bodies, torus collars, a few crates) on a ground plane under a sun, with outlines, specular and rim bands,
inverted hulls on the crates and edge anti-aliasing, rendered headless by the Celbound engine to a PNG; the
Celbound statistics are printed. Needs nothing outside this repository.

    blender -b --factory-startup --addons celbound_blender --python scripts/blender_demo.py -- --output out/demo.png
    bash scripts/demo.sh           # the same through scripts/blender_run.sh, after set-up
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import sys
import time

import bpy


def ensure_addon() -> None:
    """Under the bpy wheel (no --addons) register the add-on from the checkout."""
    if "CELBOUND" in {getattr(e, "bl_idname", "") for e in bpy.types.RenderEngine.__subclasses__()}:
        return
    sys.path.insert(
        0,
        os.environ.get("CELBOUND_ADDON_PATH")
        or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "addon"),
    )
    import celbound_blender

    celbound_blender.register()


def material(
    name: str, color: tuple[float, float, float], shade: tuple[float, float, float] | None = None
) -> bpy.types.Material:
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    mat.diffuse_color = (*color, 1.0)
    if shade is not None:
        mat.celbound.use_custom_shade_color = True
        mat.celbound.shade_color = shade
    return mat


def add(obj: bpy.types.Object, mat: bpy.types.Material, smooth: bool = True) -> bpy.types.Object:
    obj.data.materials.append(mat)
    if smooth:
        for p in obj.data.polygons:
            p.use_smooth = True
    return obj


def build_scene() -> bpy.types.Scene:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    ground = material("Ground", (0.55, 0.75, 0.45), (0.25, 0.38, 0.3))
    bodies = [
        material(f"Body{k}", c)
        for k, c in enumerate(((0.9, 0.35, 0.3), (0.3, 0.55, 0.9), (0.95, 0.8, 0.3), (0.7, 0.4, 0.85)))
    ]
    white = material("White", (0.95, 0.95, 0.95))
    crate = material("Crate", (0.85, 0.6, 0.35))
    # The artist controls: a specular band and a rim facing the light on the figures, inverted hulls on the
    # crates (constant on screen, in the line unit: 0.004 of the image height).
    for body in bodies:
        cb = body.celbound
        cb.use_specular, cb.specular_size, cb.specular_color = True, math.radians(9.0), (1.0, 0.97, 0.9)
        cb.use_rim, cb.rim_width, cb.rim_facing_light, cb.rim_color = True, 0.22, True, (1.0, 0.93, 0.8)
    crate.celbound.hull, crate.celbound.hull_width, crate.celbound.hull_color = (
        True,
        0.004,
        (0.25, 0.12, 0.05),
    )

    bpy.ops.mesh.primitive_plane_add(size=40.0)
    add(bpy.context.object, ground, smooth=False)
    for k, x in enumerate((-4.5, -1.5, 1.5, 4.5)):
        bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, segments=48, ring_count=24, location=(x, 0, 1.2))
        body = add(bpy.context.object, bodies[k])
        body.scale = (1.0, 1.0, 1.2)
        bpy.ops.mesh.primitive_monkey_add(size=1.4, location=(x, -0.05, 3.25), rotation=(0.25, 0, 0))
        head = add(bpy.context.object, bodies[k])
        head.modifiers.new("Subdivision", "SUBSURF").levels = 1
        bpy.ops.mesh.primitive_torus_add(major_radius=0.72, minor_radius=0.14, location=(x, 0, 2.25))
        add(bpy.context.object, white)
    rng = random.Random(7)
    for _ in range(10):
        s = rng.uniform(0.6, 1.3)
        bpy.ops.mesh.primitive_cube_add(
            size=s,
            location=(rng.uniform(-9, 9), rng.uniform(2.5, 9), 0.5 * s),
            rotation=(0, 0, rng.uniform(0, math.pi)),
        )
        add(bpy.context.object, crate, smooth=False)

    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(40), math.radians(-25), math.radians(-35)))
    sun = bpy.context.object
    sun.data.energy = 3.5
    sun.data.angle = math.radians(1.0)
    bpy.ops.object.camera_add(location=(0.0, -13.0, 4.5))
    cam = bpy.context.object
    cam.data.lens = 35.0
    direction = (0.0, 13.0, -2.7)
    cam.rotation_euler = (math.atan2(math.hypot(direction[0], direction[1]), -direction[2]), 0.0, 0.0)
    scene.camera = cam

    world = bpy.data.worlds.new("World")
    world.color = (0.55, 0.65, 0.8)
    world.use_nodes = True
    background = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (0.55, 0.65, 0.8, 1.0)
    background.inputs["Strength"].default_value = 0.25
    scene.world = world

    scene.render.engine = "CELBOUND"
    scene.view_settings.view_transform = "Standard"
    cb = scene.celbound
    cb.bands = 3
    cb.outline_width = 0.002
    cb.outline_width_unit = "FRACTION"
    cb.bounce_samples = 16
    cb.antialias = 4
    return scene


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description="Renders the Celbound demo scene through Blender.")
    parser.add_argument("--output", default="out/demo.png")
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=540)
    parser.add_argument("--save-blend", default="", help="also save the scene as this .blend file")
    args = parser.parse_args(argv)
    ensure_addon()
    scene = build_scene()
    scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = os.path.abspath(args.output)
    os.makedirs(os.path.dirname(scene.render.filepath), exist_ok=True)
    if args.save_blend:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save_blend))
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    elapsed = time.perf_counter() - start
    from celbound_blender import engine  # the add-on module under either install

    print(
        f"Celbound demo: wrote {args.output} ({args.width}x{args.height}) with Blender "
        f"{bpy.app.version_string} in {elapsed:.2f} s"
    )
    print(
        "Celbound statistics:", json.dumps({**engine.last_info, **engine.last_stats}, indent=2, default=str)
    )
    return 0


if __name__ == "__main__":
    as_module = sys.argv[0].endswith(".py")  # `python blender_demo.py ARGS` with the bpy wheel
    if "--" in sys.argv:
        argv = sys.argv[sys.argv.index("--") + 1 :]
    else:
        argv = sys.argv[1:] if as_module else []
    code = main(argv)
    sys.stdout.flush()
    if as_module:
        os._exit(code)  # the bpy wheel can hang at interpreter exit
    if code:
        sys.exit(code)
