"""Debian's ``blender`` binary (3.4) through scripts/blender_run.sh: ``-b --factory-startup --addons
celbound_blender FILE -E CELBOUND -f 1`` (and ``-a``), the demo command at a small resolution, and the artist
controls' panels, passes and renders in 3.4 (test_bpy_controls.py has them in 4.5)."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path


from .conftest import HERE, ROOT, needs_blender, run_blender

pytestmark = needs_blender

MAKE_SCENE = """
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=False)
scene = bpy.context.scene
scene.render.engine = "CELBOUND"
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 48, 100
scene.frame_start, scene.frame_end = 1, 2
if "{kind}" == "bad":
    me = bpy.data.meshes.new("Broken")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (float("nan"), 1, 0)], [], [(0, 1, 2)])
    scene.collection.objects.link(bpy.data.objects.new("Broken", me))
bpy.ops.wm.save_as_mainfile(filepath=r"{path}")
"""


def make_blend(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / f"{kind}.blend"
    script = tmp_path / f"make_{kind}.py"
    script.write_text(MAKE_SCENE.format(kind=kind, path=path))
    proc = run_blender(["--python", str(script)])
    assert path.exists(), proc.stdout + proc.stderr
    return path


def png_size_and_colors(path: Path) -> tuple[tuple[int, int], int]:
    """(width, height) and the number of distinct colours (8-bit RGB/RGBA, non-interlaced)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h, channels = 8, b"", 0, 0, 4
    while pos < len(data):
        n, tag = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + n]
        if tag == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            channels = {2: 3, 6: 4}[ctype]
            assert depth == 8
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * channels
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            p = {0: 0, 1: a, 2: b, 3: (a + b) // 2}.get(f)
            if p is None:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            line[i] = (line[i] + p) & 255
        rows.append(bytes(line))
        prev = line
    colors = {row[i : i + 3] for row in rows for i in range(0, stride, channels)}
    return (w, h), len(colors)


def test_render_frame_writes_png(tmp_path):
    blend = make_blend(tmp_path, "good")
    proc = run_blender(
        [str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "frame_####"), "-F", "PNG", "-f", "1"]
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    png = tmp_path / "frame_0001.png"
    assert png.exists(), proc.stdout
    size, colors = png_size_and_colors(png)
    assert size == (64, 48) and colors >= 3


def test_render_animation(tmp_path):
    blend = make_blend(tmp_path, "good")
    proc = run_blender([str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "anim_####"), "-F", "PNG", "-a"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "anim_0001.png").exists() and (tmp_path / "anim_0002.png").exists()


def test_broken_object_is_skipped_with_a_warning(tmp_path):
    blend = make_blend(tmp_path, "bad")
    proc = run_blender(
        [str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "bad_####"), "-F", "PNG", "-f", "1"]
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "bad_0001.png").exists()
    assert (
        "Celbound: object 'Broken' skipped: mesh 'Broken': vertex positions are not finite"
        in proc.stdout + proc.stderr
    )


INSTANCES = """
import bpy
bpy.ops.wm.read_factory_settings(use_empty=False)
scene = bpy.context.scene
scene.render.engine = "CELBOUND"
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 48, 100
bpy.data.objects["Cube"].hide_render = True  # the instanced object itself: only its instances render
bpy.ops.mesh.primitive_grid_add(x_subdivisions=16, y_subdivisions=16, size=4.0)
grid = bpy.context.object
ng = bpy.data.node_groups.new("Points", "GeometryNodeTree")
if hasattr(ng, "interface"):
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
else:
    ng.inputs.new("NodeSocketGeometry", "Geometry"); ng.outputs.new("NodeSocketGeometry", "Geometry")
group_in, group_out = ng.nodes.new("NodeGroupInput"), ng.nodes.new("NodeGroupOutput")
on_points, info = ng.nodes.new("GeometryNodeInstanceOnPoints"), ng.nodes.new("GeometryNodeObjectInfo")
info.inputs["Object"].default_value = bpy.data.objects["Cube"]
on_points.inputs["Scale"].default_value = (0.1, 0.1, 0.1)
ng.links.new(group_in.outputs[0], on_points.inputs["Points"])
ng.links.new(info.outputs["Geometry"], on_points.inputs["Instance"])
ng.links.new(on_points.outputs["Instances"], group_out.inputs[0])
grid.modifiers.new("GN", "NODES").node_group = ng
bpy.ops.wm.save_as_mainfile(filepath=r"{path}")
"""


def test_geometry_nodes_instances_render_without_leaking(tmp_path):
    # 256 instances of a cube. Reading the Celbound properties of the temporary object Blender makes for
    # each instance used to leave two memory blocks an instance behind, every render (and viewport sync):
    # Blender names them at exit.
    script, blend = tmp_path / "make_instances.py", tmp_path / "instances.blend"
    script.write_text(INSTANCES.format(path=blend))
    made = run_blender(["--python", str(script)])
    assert blend.exists(), made.stdout + made.stderr
    proc = run_blender(
        [str(blend), "-E", "CELBOUND", "-o", str(tmp_path / "inst_####"), "-F", "PNG", "-f", "1"]
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Not freed memory blocks" not in proc.stdout + proc.stderr, (proc.stdout + proc.stderr)[-2000:]
    size, colors = png_size_and_colors(tmp_path / "inst_0001.png")
    assert size == (64, 48) and colors >= 3


def test_demo_command(tmp_path):
    out = tmp_path / "demo.png"
    proc = run_blender(
        [
            "--python",
            str(ROOT / "scripts" / "blender_demo.py"),
            "--",
            "--output",
            str(out),
            "--width",
            "160",
            "--height",
            "90",
        ]
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Celbound statistics" in proc.stdout and "rays_primary" in proc.stdout
    size, colors = png_size_and_colors(out)
    assert size == (160, 90)
    assert colors >= 12, colors  # figures, ground, sky, shades, outlines


CONTROLS_3_4 = """
import json, math, sys, traceback
sys.path.insert(0, {here!r})
import bpy
import numpy as np
import celbound
from panel_stub import drawn
from celbound_blender import ui
from celbound_blender.export import camera, export_depsgraph
from celbound_blender.export.build import build_scene
from celbound_blender.export.settings import frame_of, render_settings

out = {{}}
try:
    scene = bpy.context.scene
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    scene.render.engine = "CELBOUND"
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 48, 100
    scene.view_settings.view_transform = "Standard"
    scene.world.use_nodes = False
    scene.world.color = (0.1, 0.1, 0.1)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.0, -6.0, 3.0), (1.13, 0.0, 0.0)
    scene.camera = cam
    bpy.ops.mesh.primitive_plane_add(size=12.0)
    bpy.context.object.name = "Ground"
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0.0, 0.0, 1.1))
    ball = bpy.context.object
    ball.name = "Ball"
    mat = bpy.data.materials.new("BallMat")
    ball.data.materials.append(mat)
    bpy.ops.object.light_add(type="SUN", rotation=(0.5, 0.8, 0.0))
    sun = bpy.context.object
    sun.data.energy = 3.0
    scene.celbound.bounces = 0

    context = dict(engine="CELBOUND", scene=scene, view_layer=scene.view_layers[0])
    out["panels"] = {{p.__name__: drawn(p, material=mat, object=ball, light=sun.data, **context)
                     for p in ui._CLASSES}}
    lights = {{}}
    for kind in ("POINT", "SPOT", "AREA", "SUN"):
        sun.data.type = kind
        lights[kind] = drawn(ui.DATA_PT_celbound_light, light=sun.data, **context)
    out["lights"] = lights

    def render(name):
        scene.render.image_settings.file_format = "OPEN_EXR"
        scene.render.image_settings.color_depth = "32"
        scene.render.filepath = {tmp!r} + "/" + name + ".exr"
        bpy.ops.render.render(write_still=True)
        img = bpy.data.images.load(scene.render.filepath)
        buf = np.empty(64 * 48 * 4, dtype=np.float32)
        img.pixels.foreach_get(buf)
        return buf.reshape(48, 64, 4)[::-1, :, :3].astype(np.float64)

    depsgraph = bpy.context.evaluated_depsgraph_get()
    frame = frame_of(scene.render)
    desc = export_depsgraph(depsgraph, camera.View.final(scene.camera, frame))
    core = celbound.render(build_scene(desc), render_settings(scene, frame))
    on_ball, on_ground = core.passes["object"] == 0, core.passes["object"] == 1
    changed = lambda a, b: np.abs(a - b).max(axis=-1) > 0
    base = render("base")
    scene.celbound.shadows = False
    no_shadows = render("no_shadows")
    scene.celbound.shadows = True
    out["shadow_pixels"] = int(changed(base, no_shadows).sum())
    ball.visible_shadow = False
    img = render("no_cast")
    out["no_cast_vs_no_shadows"] = float(np.abs(img - no_shadows)[on_ground].max())
    ball.visible_shadow = True
    sun.data.use_shadow = False
    out["light_vs_no_shadows"] = float(np.abs(render("light") - no_shadows).max())
    sun.data.use_shadow = True
    mat.celbound.emission_strength = 0.5
    out["emission_off_ball"] = int((changed(render("emission"), base) & ~on_ball).sum())
    out["emission_on_ball"] = int((changed(render("emission"), base) & on_ball).sum())

    scene.use_nodes = True
    tree = scene.node_tree
    layers = tree.nodes["Render Layers"]
    scene.view_layers[0].celbound.use_pass_lighting = True
    out["outputs"] = [o.name for o in layers.outputs if o.enabled]
    tree.links.new(layers.outputs["CelLighting"], tree.nodes["Composite"].inputs["Image"])
    lighting = render("lighting")[..., 0]
    out["lighting_background_max"] = float(lighting[core.passes["object"] < 0].max())
    out["lighting_surface_min"] = float(lighting[core.passes["object"] >= 0].min())
except Exception:
    out["exception"] = traceback.format_exc()
with open({result!r}, "w") as f:
    json.dump(out, f)
"""


def test_controls_in_blender_3_4(tmp_path):
    script = tmp_path / "controls.py"
    result = tmp_path / "controls.json"
    script.write_text(CONTROLS_3_4.format(here=str(HERE), tmp=str(tmp_path), result=str(result)))
    proc = run_blender(["--python", str(script)])
    assert result.exists(), proc.stdout + proc.stderr
    out = json.loads(result.read_text())
    assert "exception" not in out, out["exception"]
    panels = out["panels"]
    assert "visible_shadow" in panels["OBJECT_PT_celbound"]
    assert (
        "use_shadow" in panels["DATA_PT_celbound_light"]
        and "exposure" not in panels["DATA_PT_celbound_light"]
    )
    assert "shape" not in out["lights"]["AREA"]  # Blender 3.4's own DATA_PT_area shows it
    assert "specular_size" in panels["MATERIAL_PT_celbound_specular"]
    assert "use_pass_lighting" in panels["VIEWLAYER_PT_celbound_passes"]
    assert out["shadow_pixels"] > 20
    assert out["no_cast_vs_no_shadows"] == 0.0 and out["light_vs_no_shadows"] == 0.0
    assert out["emission_off_ball"] == 0 and out["emission_on_ball"] > 100
    assert (
        "CelLighting" in out["outputs"] and "CelBand" in out["outputs"] and "PruneMap" not in out["outputs"]
    )
    assert out["lighting_background_max"] == 0.0 and out["lighting_surface_min"] > 0.0
