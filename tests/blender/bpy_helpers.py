"""Scene building inside a bpy subprocess (imported by the scripts that conftest.run_bpy writes)."""

from __future__ import annotations

import json
import math
import os
import sys
import traceback

import bpy
import numpy as np

import celbound_blender

celbound_blender.register()

from blender_scene import compositor, set_world_color  # noqa: E402
from celbound_blender import engine as cb_engine  # noqa: E402
from celbound_blender.export import camera as cb_camera  # noqa: E402
from celbound_blender.export import export_depsgraph  # noqa: E402
from celbound_blender.export.build import build_scene  # noqa: E402
from celbound_blender.export.settings import frame_of, render_settings  # noqa: E402

__all__ = [
    "bpy",
    "np",
    "math",
    "cb_engine",
    "celbound_blender",
    "new_scene",
    "set_world_color",
    "compositor",
    "add_camera",
    "diffuse_material",
    "principled_material",
    "render_exr",
    "read_image",
    "core_render",
    "render_cycles_reference",
    "near_steps",
    "rgba_mix",
    "export",
    "finish",
    "look_at_rotation",
]


def finish(out: dict, path: str) -> None:
    exc = sys.exc_info()[1]
    if exc is not None:
        out["exception"] = traceback.format_exc()
    with open(path, "w") as f:
        json.dump(out, f, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # the bpy module can hang in its atexit clean-up


def new_scene(width: int = 96, height: int = 64, engine: str = "CELBOUND") -> bpy.types.Scene:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = engine
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.world = bpy.data.worlds.new("World")
    set_world_color(scene, (0.0, 0.0, 0.0))
    return scene


def look_at_rotation(location, target):
    from mathutils import Vector

    direction = Vector(target) - Vector(location)
    return direction.to_track_quat("-Z", "Y").to_euler()


def add_camera(scene, location=(0.0, -8.0, 3.0), target=(0.0, 0.0, 0.5), lens=50.0, ortho_scale=None):
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = lens
    if ortho_scale is not None:
        cam_data.type = "ORTHO"
        cam_data.ortho_scale = ortho_scale
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = location
    cam.rotation_euler = look_at_rotation(location, target)
    scene.camera = cam
    return cam


def principled_material(name, color):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    return mat


def diffuse_material(name="White", color=(1.0, 1.0, 1.0)):
    """A pure Lambertian material (Diffuse BSDF, roughness 0) for Cycles comparisons."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for n in list(nodes):
        if n.type != "OUTPUT_MATERIAL":
            nodes.remove(n)
    out = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*color, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0
    links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
    return mat


def render_exr(scene, path, animation=False):
    """Renders with the scene's engine to a 32-bit float EXR (linear, no view transform)."""
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=not animation, animation=animation)


def read_image(path) -> np.ndarray:
    """(H, W, 4) float32, top row first."""
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    buf = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(buf)
    bpy.data.images.remove(img)
    return buf.reshape(h, w, 4)[::-1].copy()


def export(scene):
    """The scene as the add-on exports it: (description, core scene, settings, frame)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    frame = frame_of(scene.render)
    desc = export_depsgraph(depsgraph, cb_camera.View.final(scene.camera, frame))
    return desc, build_scene(desc), render_settings(scene, frame), frame


def render_cycles_reference(scene, path, samples: int = 16) -> None:
    """Renders ``scene`` with Cycles to ``path`` (an EXR, :func:`render_exr`) as the direct-light reference the
    texture, vertex-colour and toon comparisons use: CPU, 16 samples, no denoising, no bounces, and a box
    pixel filter narrow enough to sample each pixel's centre."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.use_denoising, c.max_bounces = "CPU", samples, False, 0
    c.filter_width, c.pixel_filter_type = 0.01, "BOX"
    render_exr(scene, path)


def rgba_mix(nt, blend: str = "MIX"):
    """A Mix node (colour data) in ``nt``: (its inputs by identifier — Factor_Float, A_Color, B_Color, … —
    and its colour result socket)."""
    node = nt.nodes.new("ShaderNodeMix")
    node.data_type, node.blend_type = "RGBA", blend
    return {s.identifier: s for s in node.inputs}, next(
        s for s in node.outputs if s.identifier == "Result_Color"
    )


def near_steps(values, threshold: float) -> np.ndarray:
    """The pixels on either side of a step of more than ``threshold`` to a neighbour along either axis (the
    largest over the channels of an (H, W, C) array): where Cycles' pixel filter blends what Celbound samples
    at pixel centres, left out of comparisons with Cycles."""
    values = np.asarray(values, dtype=np.float64)
    near = np.zeros(values.shape[:2], bool)
    for axis in (0, 1):
        step = np.abs(np.diff(values, axis=axis))
        if step.ndim == 3:
            step = step.max(axis=-1)
        step = step > threshold
        pad = [(0, 0), (0, 0)]
        pad[axis] = (1, 0)
        near |= np.pad(step, pad)
        pad[axis] = (0, 1)
        near |= np.pad(step, pad)
    return near


def core_render(scene):
    import celbound

    desc, core_scene, settings, frame = export(scene)
    return celbound.render(core_scene, settings), desc
