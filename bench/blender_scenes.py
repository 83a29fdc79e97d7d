"""The benchmark scenes (pan, layered, crowd) as Blender scenes, built with bpy from the very recording the
core renders (``celbound.bench.scenes.build(name, quick).recording``), so every renderer gets the same scene.

Run inside a Python that has ``bpy`` (the pinned wheel, Blender 4.5):

    .venv/bin/python bench/blender_scenes.py --scene crowd [--quick] [--look celbound] [--save crowd.blend]

or import it (bench/peers.py does) and call :func:`build`. What maps to what:

- one bpy mesh per recorded mesh, linked by every object that instances it (real instancing: objects share
  the mesh datablock); smooth shading with the recorded per-vertex normals as custom split normals, flat
  faces where the recording has no normals; per-triangle material slots;
- one object per recorded instance with its ``matrix_world``; an instance's material list (slot → material)
  becomes object-linked material slots, so instances of one mesh can wear different materials;
- lights in the core's (= Cycles') units: sun strength W/m² and angle, point/spot/area power in W, radius as
  ``shadow_soft_size``, the light's -Z axis along ``direction``;
- the world's background colour and strength (Background node), the camera's matrix, lens, sensor and clip
  range; the pan's camera is keyed on every one of its 240 frames (24 fps) from ``camera_at(frame)``.

Materials depend on the *look*, the set-up an artist would make for each renderer:

- ``celbound``: a Principled BSDF with the base colour (what the add-on reads) plus ``material.celbound``
  from the recorded toon settings (shade colour, bands, thresholds, outline) when the add-on is registered;
- ``cycles_toon``: a Toon BSDF (diffuse component) with the base colour, size 0.75 and smooth 0.0: one hard
  terminator at 67.5° from the light, i.e. two bands, lit and unlit (Blender's default size 0.5 would leave
  the ground planes of these scenes, 46° from their suns, unlit);
- ``eevee_toon``: Diffuse BSDF (white) → Shader to RGB → ColorRamp (constant, two stops: the shade colour
  below 0.5, the base colour from 0.5: the core's two uniform bands) → Emission.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The add-on from this checkout; the celbound package is the installed one (scripts/setup.sh builds it:
# the checkout's python/ has no compiled _core).
_addon = os.path.join(ROOT, "addon")
if _addon not in sys.path:
    sys.path.insert(0, _addon)

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

LOOKS = ("celbound", "cycles_toon", "eevee_toon")
SHADE_FACTOR = (
    0.4  # the core's default shade colour: 0.4 × base colour (native/include/celbound/material.hpp)
)
# Toon BSDF: lit within size·90° of the light, hard edge. 0.75 (67.5°) puts the terminator near Celbound's band
# edge (L = 0.5) under the benchmark suns; Blender's default 0.5 (45°) leaves their ground planes unlit.
TOON_SIZE, TOON_SMOOTH = 0.75, 0.0
RAMP_THRESHOLD = 0.5  # two uniform bands: band 1 where the lighting L ≥ 0.5


def _matrix(m: Any) -> Matrix:
    return Matrix(np.asarray(m, dtype=np.float64).reshape(4, 4).tolist())


# ----------------------------------------------------------------------------------------------- meshes
def make_mesh(name: str, data: dict[str, Any], slots: int) -> bpy.types.Mesh:
    positions = np.asarray(data["positions"], dtype=np.float32).reshape(-1, 3)
    tris = np.asarray(data["triangles"], dtype=np.int32).reshape(-1, 3)
    mesh = bpy.data.meshes.new(name)
    nv, nt = len(positions), len(tris)
    mesh.vertices.add(nv)
    mesh.vertices.foreach_set("co", positions.ravel())
    mesh.loops.add(3 * nt)
    mesh.loops.foreach_set("vertex_index", tris.ravel())
    mesh.polygons.add(nt)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * nt, 3, dtype=np.int32))
    if data.get("material_indices") is not None:
        mesh.polygons.foreach_set("material_index", np.asarray(data["material_indices"], dtype=np.int32))
    if data.get("uvs") is not None:
        uvs = np.asarray(data["uvs"], dtype=np.float32).reshape(-1, 2)
        layer = mesh.uv_layers.new(name="UVMap")
        layer.data.foreach_set("uv", uvs[tris.ravel()].ravel())
    mesh.update(calc_edges=True)
    normals = data.get("normals")
    if normals is not None:
        mesh.polygons.foreach_set("use_smooth", np.ones(nt, dtype=bool))
        n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        mesh.normals_split_custom_set_from_vertices([tuple(v) for v in n])
    else:
        mesh.polygons.foreach_set("use_smooth", np.zeros(nt, dtype=bool))
    for _ in range(slots):
        mesh.materials.append(None)
    mesh.update()
    return mesh


# -------------------------------------------------------------------------------------------- materials
def _clear_nodes(mat: bpy.types.Material) -> tuple[Any, Any, Any]:
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    out.location = (400, 0)
    return nodes, links, out


def _shade(kw: dict[str, Any]) -> tuple[float, float, float]:
    base = tuple(kw.get("base_color", (0.8, 0.8, 0.8)))
    shade = kw.get("shade_color")
    return tuple(shade) if shade is not None else tuple(SHADE_FACTOR * c for c in base)


def make_material(name: str, kw: dict[str, Any], look: str) -> bpy.types.Material:
    base = tuple(float(c) for c in kw.get("base_color", (0.8, 0.8, 0.8)))
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (*base, 1.0)
    nodes, links, out = _clear_nodes(mat)
    if look == "celbound":
        bsdf = nodes.new("ShaderNodeBsdfPrincipled")
        bsdf.inputs["Base Color"].default_value = (*base, 1.0)
        links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
        cb = getattr(mat, "celbound", None)
        if cb is not None:
            if kw.get("shade_color") is not None:
                cb.use_custom_shade_color = True
                cb.shade_color = tuple(kw["shade_color"])
            if kw.get("thresholds"):
                cb.band_mode = "THRESHOLDS"
                cb.thresholds = ", ".join(f"{t:g}" for t in kw["thresholds"])
            elif kw.get("bands", 0):
                cb.band_mode = "COUNT"
                cb.bands = int(kw["bands"])
            cb.outline = bool(kw.get("outline", True))
            cb.outline_width = float(kw.get("outline_width", 0.0))
            if kw.get("outline_color") is not None:
                cb.use_outline_color = True
                cb.outline_color = tuple(kw["outline_color"])
    elif look == "cycles_toon":
        toon = nodes.new("ShaderNodeBsdfToon")
        toon.component = "DIFFUSE"
        toon.inputs["Color"].default_value = (*base, 1.0)
        toon.inputs["Size"].default_value = TOON_SIZE
        toon.inputs["Smooth"].default_value = TOON_SMOOTH
        links.new(toon.outputs["BSDF"], out.inputs["Surface"])
    elif look == "eevee_toon":
        diffuse = nodes.new("ShaderNodeBsdfDiffuse")
        diffuse.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        diffuse.location = (-600, 0)
        to_rgb = nodes.new("ShaderNodeShaderToRGB")
        to_rgb.location = (-400, 0)
        ramp = nodes.new("ShaderNodeValToRGB")
        ramp.location = (-200, 0)
        ramp.color_ramp.interpolation = "CONSTANT"
        stops = ramp.color_ramp.elements
        stops[0].position, stops[0].color = 0.0, (*_shade(kw), 1.0)
        stops[1].position, stops[1].color = RAMP_THRESHOLD, (*base, 1.0)
        emission = nodes.new("ShaderNodeEmission")
        emission.inputs["Strength"].default_value = 1.0
        emission.location = (100, 0)
        links.new(diffuse.outputs["BSDF"], to_rgb.inputs["Shader"])
        links.new(to_rgb.outputs["Color"], ramp.inputs["Fac"])
        links.new(ramp.outputs["Color"], emission.inputs["Color"])
        links.new(emission.outputs["Emission"], out.inputs["Surface"])
    else:
        raise ValueError(f"look: unknown {look!r} (expected one of {', '.join(LOOKS)})")
    if kw.get("texture") is not None:
        print(f"blender_scenes: material {name}: textures are not carried over", file=sys.stderr)
    return mat


# ------------------------------------------------------------------------------------ lights and world
def make_light(index: int, type_: str, kw: dict[str, Any], scene: bpy.types.Scene) -> bpy.types.Object:
    light = bpy.data.lights.new(f"{type_}.{index}", type_.upper())
    light.energy = float(
        kw.get("energy", 3.14159 if type_ == "sun" else 1000.0 if type_ != "area" else 100.0)
    )
    light.color = tuple(kw.get("color", (1.0, 1.0, 1.0)))
    if type_ == "sun":
        light.angle = float(kw.get("angle", 0.0))
    elif type_ in ("point", "spot"):
        light.shadow_soft_size = float(kw.get("radius", 0.1))
        if type_ == "spot":
            light.spot_size = float(kw.get("spot_size", 0.785))
            light.spot_blend = float(kw.get("spot_blend", 0.15))
    elif type_ == "area":
        light.shape = str(kw.get("shape", "square")).upper()
        light.size = float(kw.get("size", 1.0))
        if kw.get("size_y") is not None:
            light.size_y = float(kw["size_y"])
    ob = bpy.data.objects.new(light.name, light)
    scene.collection.objects.link(ob)
    if kw.get("transform") is not None:
        ob.matrix_world = _matrix(kw["transform"])
    else:
        direction = Vector(kw.get("direction", (0.0, 0.0, -1.0))).normalized()
        rot = direction.to_track_quat("-Z", "Y").to_matrix().to_4x4()
        rot.translation = Vector(kw.get("position", (0.0, 0.0, 0.0 if type_ == "sun" else 5.0)))
        ob.matrix_world = rot
    return ob


def make_world(kw: dict[str, Any], scene: bpy.types.Scene) -> None:
    world = bpy.data.worlds.new("World")
    color = tuple(kw.get("color", (0.05, 0.05, 0.05)))
    strength = float(kw.get("strength", 1.0))
    world.color = color
    world.use_nodes = True
    bg = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    bg.inputs["Color"].default_value = (*color, 1.0)
    bg.inputs["Strength"].default_value = strength
    scene.world = world
    scene.render.film_transparent = bool(kw.get("transparent", False))


def make_camera(
    kw: dict[str, Any], scene: bpy.types.Scene, camera_at=None, frames: int = 0
) -> bpy.types.Object:
    cam = bpy.data.cameras.new("Camera")
    cam.type = {"perspective": "PERSP", "orthographic": "ORTHO", "ortho": "ORTHO"}[
        kw.get("type", "perspective")
    ]
    cam.sensor_width = float(kw.get("sensor_width", 36.0))
    cam.sensor_height = float(kw.get("sensor_height", 24.0))
    cam.sensor_fit = str(kw.get("sensor_fit", "auto")).upper()
    if kw.get("fov") is not None:
        cam.lens_unit = "FOV"
        cam.angle = float(kw["fov"])
    else:
        cam.lens = float(kw.get("lens", 50.0))
    cam.shift_x, cam.shift_y = float(kw.get("shift_x", 0.0)), float(kw.get("shift_y", 0.0))
    cam.ortho_scale = float(kw.get("ortho_scale", 6.0))
    cam.clip_start, cam.clip_end = float(kw.get("clip_start", 0.1)), float(kw.get("clip_end", 1000.0))
    ob = bpy.data.objects.new("Camera", cam)
    scene.collection.objects.link(ob)
    scene.camera = ob
    if camera_at is not None and frames:
        prev = None
        for f in range(1, frames + 1):
            m = _matrix(camera_at(f))
            loc, rot, _ = m.decompose()
            euler = rot.to_euler("XYZ") if prev is None else rot.to_euler("XYZ", prev)
            prev = euler
            ob.location, ob.rotation_euler = loc, euler
            ob.keyframe_insert("location", frame=f)
            ob.keyframe_insert("rotation_euler", frame=f)
    if kw.get("transform") is not None:
        ob.matrix_world = _matrix(kw["transform"])
    return ob


# ------------------------------------------------------------------------------------------------ scene
def new_scene(width: int, height: int) -> bpy.types.Scene:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    return scene


def from_recording(
    recording: Any,
    look: str = "celbound",
    width: int = 1920,
    height: int = 1080,
    camera_at=None,
    frames: int = 0,
    fps: int = 24,
) -> dict[str, Any]:
    """Builds a fresh Blender scene (factory settings, empty) from a ``SceneRecorder``; returns counts."""
    if look not in LOOKS:
        raise ValueError(f"look: unknown {look!r} (expected one of {', '.join(LOOKS)})")
    scene = new_scene(width, height)
    mats = [make_material(f"M{i:03d}", kw, look) for i, kw in enumerate(recording.materials)]
    # Slots per mesh: the most any of its instances maps, or its triangles use.
    slots = [1] * len(recording.meshes)
    for m, data in enumerate(recording.meshes):
        if data.get("material_indices") is not None and len(data["material_indices"]):
            slots[m] = max(slots[m], int(np.max(data["material_indices"])) + 1)
    for inst in recording.instances:
        if inst["materials"] is not None:
            slots[inst["mesh"]] = max(slots[inst["mesh"]], len(inst["materials"]))
    meshes = [make_mesh(f"Mesh{m:03d}", data, slots[m]) for m, data in enumerate(recording.meshes)]
    collection = scene.collection
    for i, inst in enumerate(recording.instances):
        ob = bpy.data.objects.new(f"I{i:05d}", meshes[inst["mesh"]])
        collection.objects.link(ob)
        if inst["transform"] is not None:
            ob.matrix_world = _matrix(inst["transform"])
        ob["celbound_object_id"] = int(inst["object_id"])
        mapping = inst["materials"]
        for s, slot in enumerate(ob.material_slots):
            mid = mapping[s] if mapping is not None and s < len(mapping) else (s if mapping is None else None)
            slot.link = "OBJECT"
            slot.material = mats[mid] if mid is not None and 0 <= mid < len(mats) else None
    for i, (type_, kw) in enumerate(recording.lights):
        make_light(i, type_, kw, scene)
    make_world(recording.world, scene)
    make_camera(recording.camera, scene, camera_at, frames)
    if frames:
        scene.frame_start, scene.frame_end = 1, frames
        scene.render.fps = fps
    scene.frame_set(1)
    return counts(scene)


def counts(scene: bpy.types.Scene) -> dict[str, int]:
    """Triangles of the unique meshes and over all instances, as Blender evaluates them."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    unique: dict[int, int] = {}
    instanced = objects = 0
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type != "MESH":
            continue
        mesh = ob.data
        key = mesh.original.as_pointer() if hasattr(mesh, "original") else mesh.as_pointer()
        if key not in unique:
            mesh.calc_loop_triangles()
            unique[key] = len(mesh.loop_triangles)
        instanced += unique[key]
        objects += 1
    return {
        "meshes": len(unique),
        "triangles": sum(unique.values()),
        "triangles_instanced": instanced,
        "instances": objects,
        "lights": sum(1 for ob in scene.objects if ob.type == "LIGHT"),
        "mesh_datablocks": len(bpy.data.meshes),
    }


def build(name: str, quick: bool = False, look: str = "celbound", width: int = 1920, height: int = 1080):
    """The benchmark scene ``name`` in Blender; returns (BenchScene from the core, Blender counts). Raises if
    the Blender scene's size differs from the core's."""
    from celbound.bench import scenes

    bs = scenes.build(name, quick)
    rec = bs.recording
    got = from_recording(
        rec,
        look,
        width,
        height,
        camera_at=bs.camera_at,
        frames=scenes.PAN_FRAMES if bs.camera_at is not None else 0,
        fps=scenes.PAN_FPS,
    )
    want_instanced = sum(len(rec.meshes[i["mesh"]]["triangles"]) for i in rec.instances)
    want = {
        "triangles": rec.triangle_count,
        "triangles_instanced": want_instanced,
        "instances": rec.instance_count,
        "meshes": len(rec.meshes),
        "lights": len(rec.lights),
    }
    bad = {k: (got[k], v) for k, v in want.items() if got[k] != v}
    if bad:
        raise RuntimeError(f"{name}: the Blender scene differs from the core's (blender, core): {bad}")
    got["core_triangles"] = bs.triangles
    return bs, got


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description="Builds a benchmark scene in Blender (bpy) from the core's recording"
    )
    p.add_argument("--scene", default="crowd", help="pan, layered or crowd")
    p.add_argument("--quick", action="store_true", help="the small version of the scene")
    p.add_argument("--look", default="celbound", choices=LOOKS)
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument("--save", help="write the scene to this .blend file")
    args = p.parse_args(argv)
    if args.look == "celbound":
        import celbound_blender

        celbound_blender.register()
    _, got = build(args.scene, args.quick, args.look, args.width, args.height)
    print(f"{args.scene}: {got}")
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))
    return 0


if __name__ == "__main__":
    rc = 1
    try:
        rc = main()
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else 2
    except BaseException:
        import traceback

        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)  # the bpy module can hang in its atexit clean-up
