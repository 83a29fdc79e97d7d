"""The add-on inside Blender 4.5 (the pinned bpy wheel), each test in a fresh process."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

pytestmark = needs_bpy

TEST_SCENE = """
scene = new_scene(96, 64)
add_camera(scene)
red = principled_material("Red", (0.8, 0.2, 0.1))
blue = principled_material("Blue", (0.1, 0.3, 0.9))
bpy.ops.mesh.primitive_plane_add(size=10.0)
bpy.context.object.data.materials.append(blue)
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(-1.2, 0, 1))
sphere = bpy.context.object
sphere.data.materials.append(red)
for p in sphere.data.polygons:
    p.use_smooth = True
bpy.ops.mesh.primitive_cube_add(size=1.2, location=(1.5, 0.5, 0.6))
cube = bpy.context.object
cube.modifiers.new("Bevel", "BEVEL").width = 0.1
cube.data.materials.append(red)
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.3, 0.4))
bpy.context.object.data.energy = 3.0
bpy.ops.object.light_add(type="POINT", location=(2, -2, 3))
bpy.context.object.data.energy = 300.0
set_world_color(scene, (0.1, 0.1, 0.12))
"""


def test_engine_registers(tmp_path):
    out = run_bpy(
        """
import celbound_blender.ui as ui
engines = lambda: [getattr(e, "bl_idname", "") for e in bpy.types.RenderEngine.__subclasses__() if e.is_registered]
out["engines"] = engines()
scene = new_scene()
out["engine"] = scene.render.engine
out["bands"] = scene.celbound.bands
mat = bpy.data.materials.new("M")
out["mat_outline"] = mat.celbound.outline
out["panels"] = sorted(p.__name__ for p in ui._added_to)
out["own_panels"] = [c.__name__ for c in ui._CLASSES]
celbound_blender.unregister()
out["after"] = engines()
out["has_props"] = hasattr(bpy.types.Scene, "celbound")
""",
        tmp_path,
    )
    assert "CELBOUND" in out["engines"] and out["engine"] == "CELBOUND"
    assert out["bands"] == 3 and out["mat_outline"] is True
    for name in (
        "DATA_PT_light",
        "DATA_PT_camera",
        "DATA_PT_lens",
        "RENDER_PT_format",
        "RENDER_PT_output",
        "RENDER_PT_color_management",
        "RENDER_PT_frame_range",
        "MATERIAL_PT_preview",
    ):
        assert name in out["panels"], name
    assert "MATERIAL_PT_celbound" in out["own_panels"]
    assert "CELBOUND" not in out["after"] and not out["has_props"]


def test_render_matches_core(tmp_path):
    out = run_bpy(
        TEST_SCENE
        + """
render_exr(scene, str(tmp_path / "f.exr") if False else "f.exr")
blender = read_image("f.exr")
direct, desc = core_render(scene)
out["max_diff"] = float(np.abs(blender - direct.image).max())
out["shape"] = blender.shape
out["lit"] = float((blender[..., :3].sum(-1) > 0.3).mean())
out["instances"] = len(desc.instances)
out["lights"] = [l.type for l in desc.lights]
out["colors"] = len(np.unique(np.round(blender[..., :3], 3).reshape(-1, 3), axis=0))
""",
        tmp_path,
    )
    assert out["shape"] == [64, 96, 4]
    assert out["max_diff"] == 0.0
    assert out["instances"] == 3 and sorted(out["lights"]) == ["point", "sun"]
    assert out["lit"] > 0.2 and out["colors"] >= 4


def test_passes_exist_with_sizes(tmp_path):
    out = run_bpy(
        TEST_SCENE
        + """
from celbound_blender import result as cb_result
seen = {}
original = cb_result.write_result
def spy(engine, res, w, h, layer=""):
    r = engine.begin_result(0, 0, w, h, layer=layer)
    seen.update({p.name: (len(p.rect), p.channels) for p in r.layers[0].passes})
    engine.end_result(r, cancel=True)
    original(engine, res, w, h, layer)
cb_result.write_result = spy
scene.render.resolution_percentage = 50
render_exr(scene, "p.exr")
out["passes"] = dict(seen)
render_exr(scene, "p2.exr")
out["passes2"] = dict(seen)
scene.celbound.pruning = "OFF"
seen.clear()
render_exr(scene, "q.exr")
out["passes_off"] = dict(seen)
""",
        tmp_path,
    )
    n = 48 * 32
    expected = {
        "Combined": [n, 4],
        "Depth": [n, 1],
        "Normal": [n, 3],
        "CelBand": [n, 1],
        "Outline": [n, 1],
        "PruneMap": [n, 1],
    }
    assert out["passes"] == expected
    assert "PruneMap" not in out["passes_off"] and out["passes_off"]["CelBand"] == [n, 1]


def test_border_and_percentage(tmp_path):
    out = run_bpy(
        TEST_SCENE
        + """
scene.render.resolution_x, scene.render.resolution_y = 200, 120
scene.render.resolution_percentage = 50
scene.celbound.outline = False  # see test_core_region_with_outlines
full, _ = core_render(scene)
r = scene.render
r.use_border = True
r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.1, 0.65, 0.25, 0.9
r.use_crop_to_border = True
render_exr(scene, "crop.exr")
crop = read_image("crop.exr")
r.use_crop_to_border = False
render_exr(scene, "nocrop.exr")
nocrop = read_image("nocrop.exr")
from celbound_blender.export.settings import frame_of
f = frame_of(r)
out["frame"] = (f.x0, f.y0, f.x1, f.y1)
out["region"] = f.core_region()
x0, y0, x1, y1 = f.core_region()
out["crop_shape"] = crop.shape
out["crop_diff"] = float(np.abs(crop - full.image[y0:y1, x0:x1]).max())
out["nocrop_shape"] = nocrop.shape
out["nocrop_diff"] = float(np.abs(nocrop[y0:y1, x0:x1] - full.image[y0:y1, x0:x1]).max())
mask = np.ones(nocrop.shape[:2], bool); mask[y0:y1, x0:x1] = False
out["outside_max"] = float(np.abs(nocrop[mask]).max())
""",
        tmp_path,
    )
    # 100x60 pixels; border x 0.1..0.65 -> 10..65, y (bottom-up) 0.25..0.9 -> 15..54 (truncated)
    assert out["frame"] == [10, 15, 65, 54]
    assert out["region"] == [10, 6, 65, 45]
    assert out["crop_shape"] == [39, 55, 4] and out["crop_diff"] == 0.0
    assert out["nocrop_shape"] == [60, 100, 4] and out["nocrop_diff"] == 0.0
    assert out["outside_max"] == 0.0


def test_core_region_with_outlines(tmp_path):
    """A region (border) render traces a margin for its outlines: lines at its border are the full frame's."""
    out = run_bpy(
        TEST_SCENE
        + """
import celbound
scene.render.resolution_x, scene.render.resolution_y = 200, 120
scene.render.resolution_percentage = 50
desc, cs, st, fr = __import__("bpy_helpers").export(scene)
full = celbound.render(cs, st)
st.region = (10, 6, 65, 45)
part = celbound.render(cs, st)
out["diff"] = float(np.abs(part.image - full.image[6:45, 10:65]).max())
""",
        tmp_path,
    )
    assert out["diff"] == 0.0


def test_instanced_collection_renders_every_instance(tmp_path):
    out = run_bpy(
        """
scene = new_scene(120, 40)
add_camera(scene, location=(0, 0, 10), target=(0, 0, 0), ortho_scale=12.0)
coll = bpy.data.collections.new("Thing")
mesh = bpy.data.meshes.new("Box")
import bmesh
bm = bmesh.new(); bmesh.ops.create_cube(bm, size=1.5); bm.to_mesh(mesh); bm.free()
mesh.materials.append(principled_material("Red", (1.0, 0.0, 0.0)))
coll.objects.link(bpy.data.objects.new("Box", mesh))
for k, x in enumerate((-4.0, 0.0, 4.0)):
    empty = bpy.data.objects.new(f"Inst{k}", None)
    empty.instance_type = "COLLECTION"
    empty.instance_collection = coll
    empty.location = (x, 0, 0)
    scene.collection.objects.link(empty)
bpy.ops.object.light_add(type="SUN")
scene.celbound.outline = False
set_world_color(scene, (0, 0, 0))
render_exr(scene, "i.exr")
img = read_image("i.exr")
red = (img[..., 0] > 0.05) & (img[..., 1] < 0.01)
cols = red.any(axis=0)
out["runs"] = int(np.sum(np.diff(cols.astype(int)) == 1) + cols[0])
out["info"] = dict(cb_engine.last_info)
desc, *_ = __import__("bpy_helpers").export(scene)
out["instances"] = [i.name for i in desc.instances]
out["meshes"] = len(desc.meshes)
""",
        tmp_path,
    )
    assert out["runs"] == 3
    assert len(out["instances"]) == 3 and out["meshes"] == 1
    assert out["info"]["meshes_exported"] == 1


def test_broken_object_is_skipped_with_a_warning(tmp_path):
    """A NaN vertex skips its object, not the frame (as Cycles renders past broken geometry): the rest renders
    exactly as without it and the report names the object once (issue #17)."""
    out = run_bpy(
        TEST_SCENE
        + """
render_exr(scene, "good.exr")
good = read_image("good.exr")
bad = bpy.data.meshes.new("Broken")
bad.from_pydata([(0, 0, 0), (1, 0, 0), (float("nan"), 1, 0)], [], [(0, 1, 2)])
scene.collection.objects.link(bpy.data.objects.new("Broken", bad))
render_exr(scene, "bad.exr")
out["warnings"] = cb_engine.last_info["warnings"]
out["same"] = bool(np.array_equal(read_image("bad.exr"), good))
out["good"] = float(good[..., :3].max())
""",
        tmp_path,
    )
    skipped = [w for w in out["warnings"] if "'Broken' skipped" in w]
    assert len(skipped) == 1 and "not finite" in skipped[0], out["warnings"]
    assert out["same"] and out["good"] > 0.1


def test_cancel(tmp_path):
    out = run_bpy(
        TEST_SCENE
        + """
import time
calls = []
def test_break(self):
    calls.append(1)
    return True
cb_engine.CelboundRenderEngine.cancel_requested = test_break  # as if Esc were pressed
scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
scene.celbound.bounce_samples = 256
t = time.perf_counter()
render_exr(scene, "c.exr")
out["seconds"] = time.perf_counter() - t
out["calls"] = len(calls)
out["info"] = dict(cb_engine.last_info)
out["stats"] = dict(cb_engine.last_stats)
""",
        tmp_path,
    )
    assert out["calls"] >= 1
    assert out["info"] == {"cancelled": True}
    assert out["stats"] == {}
    assert out["seconds"] < 10


def test_animation_keeps_scene_when_only_camera_moves(tmp_path):
    out = run_bpy(
        TEST_SCENE
        + """
cam = scene.camera
cam.location = (0, -8, 3); cam.keyframe_insert("location", frame=1)
cam.location = (1, -8, 3); cam.keyframe_insert("location", frame=3)
scene.frame_start, scene.frame_end = 1, 3
infos = []
def post(*_):
    infos.append({**cb_engine.last_info, "nodes_reused": cb_engine.last_stats.get("nodes_reused", -1)})
bpy.app.handlers.render_post.append(post)
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = "frames/f_"
bpy.ops.render.render(animation=True)
out["infos"] = infos
import os
out["files"] = sorted(os.listdir("frames"))
""",
        tmp_path,
    )
    infos = out["infos"]
    assert out["files"] == ["f_0001.png", "f_0002.png", "f_0003.png"]
    assert [i["scene_kept"] for i in infos] == [False, True, True]
    assert [i["meshes_exported"] for i in infos] == [3, 0, 0]
    assert infos[1]["nodes_reused"] > 0 and infos[2]["nodes_reused"] > 0


def test_animation_frames_equal_frames_rendered_alone_however_small_the_change(tmp_path):
    """A mesh export is kept from frame to frame where only a few ulp of evaluation noise tell the meshes
    apart (the test above: Bevel's UVs), not where a colour fades or a UV scrolls by less than the key's grid
    cell: frames 2 and 3 of the job showed frame 1's colours and texture."""
    out = run_bpy(
        """
scene = new_scene(96, 64)
add_camera(scene)
bpy.ops.mesh.primitive_plane_add(size=10.0)
ground = bpy.context.object
image = bpy.data.images.new("Grid", 256, 256, float_buffer=True)
image.generated_type = "COLOR_GRID"
grid = principled_material("Grid", (1.0, 1.0, 1.0))
tex = grid.node_tree.nodes.new("ShaderNodeTexImage")
tex.image = image
grid.node_tree.links.new(tex.outputs["Color"], grid.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
ground.data.materials.append(grid)
warp = ground.modifiers.new("Scroll", "UV_WARP")
for frame, u in ((1, 0.0), (2, 4e-6), (3, 8e-6)):  # 2^-16 is 1.5e-5
    warp.offset = (u, 0.0)
    warp.keyframe_insert("offset", frame=frame)
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0, 0, 1))
sphere = bpy.context.object
sphere.data.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
faded = principled_material("Faded", (1.0, 1.0, 1.0))
vc = faded.node_tree.nodes.new("ShaderNodeVertexColor")
vc.layer_name = "Col"
faded.node_tree.links.new(vc.outputs["Color"], faded.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
sphere.data.materials.append(faded)
RED = {1: 0.5, 2: 0.50005, 3: 0.5001}  # 2^-12 is 2.4e-4

def fade(sc, *_):
    attr = sphere.data.color_attributes["Col"]
    attr.data.foreach_set("color", [RED[sc.frame_current], 0.3, 0.2, 1.0] * len(sphere.data.vertices))
    sphere.data.update()

bpy.app.handlers.frame_change_pre.append(fade)
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.3, 0.4))
set_world_color(scene, (0.1, 0.1, 0.12))
scene.frame_start, scene.frame_end = 1, 3
render_exr(scene, "anim_", animation=True)  # one job, as blender -b -a
from celbound_blender import session
frames = {}
for f in RED:
    scene.frame_set(f)
    session.end_jobs()
    render_exr(scene, f"alone_{f}.exr")
    job, alone = read_image(f"anim_{f:04d}.exr"), read_image(f"alone_{f}.exr")
    frames[f] = job
    out[f"frame {f}"] = float(np.abs(job - alone).max())
out["frame 3 vs 1"] = float(np.abs(frames[3] - frames[1]).max())
""",
        tmp_path,
    )
    assert out["frame 3 vs 1"] > 1e-5, "test set-up: the fade and the scroll should show"
    for f in (1, 2, 3):
        assert out[f"frame {f}"] == 0.0, f"frame {f} of the job differs from the frame alone: {out}"


def test_an_object_placed_at_nan_on_one_frame_comes_back_on_the_next(tmp_path):
    """An object whose location is NaN on frame 1 only (a driver, a frame handler) is skipped there, with a
    warning, and rendered on frames 2 and 3: the kept core scene left it out for the rest of the job (a move
    of a skipped instance was dropped; the viewport kept it out the same way, QA)."""
    out = run_bpy(
        """
scene = new_scene(48, 32)
add_camera(scene)
bpy.ops.mesh.primitive_cube_add(); cube = bpy.context.object
bpy.ops.object.light_add(type="SUN")

def place(sc, *_):
    cube.location.x = float("nan") if sc.frame_current == 1 else 0.0

bpy.app.handlers.frame_change_pre.append(place)
triangles = {}
bpy.app.handlers.render_post.append(
    lambda sc, *_: triangles.__setitem__(sc.frame_current, cb_engine.last_stats.get("triangles_instanced"))
)
scene.frame_start, scene.frame_end = 1, 3
scene.render.filepath = "frames/f_"
scene.render.image_settings.file_format = "PNG"
bpy.ops.render.render(animation=True)
out["triangles"] = [triangles[f] for f in (1, 2, 3)]
""",
        tmp_path,
    )
    assert out["triangles"] == [0, 12, 12], out


def test_material_colors_from_nodes(tmp_path):
    out = run_bpy(
        """
mat = principled_material("P", (0.2, 0.4, 0.6))
from celbound_blender.export.material import export_material
d = export_material(mat)
out["base"] = d.base_color
out["shade"] = d.shade_color
img = bpy.data.images.new("T", 4, 2)
img.pixels.foreach_set(np.tile([0.5, 0.25, 1.0, 1.0], 8).astype(np.float32))
tex = mat.node_tree.nodes.new("ShaderNodeTexImage"); tex.image = img
bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
mat.celbound.band_mode = "THRESHOLDS"; mat.celbound.thresholds = "0.2, 0.6"
mat.celbound.use_custom_shade_color = True; mat.celbound.shade_color = (0.1, 0.0, 0.2)
d = export_material(mat)
out["tex_shape"] = d.texture.shape
out["tex_px"] = d.texture[0, 0]
out["base2"] = d.base_color; out["shade2"] = d.shade_color; out["thr"] = d.thresholds
diffuse = diffuse_material("D", (0.3, 0.6, 0.9))
out["diffuse"] = export_material(diffuse).base_color
""",
        tmp_path,
    )
    assert np.allclose(out["base"], (0.2, 0.4, 0.6)) and out["shade"] is None
    assert out["tex_shape"] == [2, 4, 4] and np.allclose(out["base2"], (1, 1, 1))
    srgb = lambda x: ((x + 0.055) / 1.055) ** 2.4  # noqa: E731  (an 8-bit sRGB image is linearized)
    assert np.allclose(out["tex_px"][:3], [srgb(0.5), srgb(0.25), 1.0], atol=0.01)
    assert np.allclose(out["shade2"], (0.1, 0.0, 0.2)) and out["thr"] == [0.2, 0.6]
    assert np.allclose(out["diffuse"], (0.3, 0.6, 0.9))


def test_bad_thresholds_name_the_material_and_what_is_wrong(tmp_path):
    out = run_bpy(
        """
from celbound_blender.export.description import ExportError
from celbound_blender.export.material import export_material
mat = principled_material("Skin", (0.8, 0.6, 0.5))
mat.celbound.band_mode = "THRESHOLDS"
out["errors"] = {}
for text in ("nan, 0.5", "0.2, inf", "", " , ", "0.6, 0.2", "a, b", "0.3, 1e40", "0.1, 0.1000000000001"):
    mat.celbound.thresholds = text
    try:
        export_material(mat)
        out["errors"][text] = None
    except ExportError as e:
        out["errors"][text] = str(e)
""",
        tmp_path,
    )
    errors = out["errors"]
    assert all(e is not None and e.startswith("material 'Skin': ") for e in errors.values()), errors
    assert "finite" in errors["nan, 0.5"] and "finite" in errors["0.2, inf"], errors
    assert "empty" in errors[""] and "empty" in errors[" , "], errors
    assert "ascending" in errors["0.6, 0.2"] and "numbers" in errors["a, b"], errors
    # As the core holds them (float32): beyond its range, and equal there (the core's error named no material).
    assert "finite" in errors["0.3, 1e40"] and "ascending" in errors["0.1, 0.1000000000001"], errors


def test_compositor_render_layers_of_another_scene(tmp_path):
    """A Render Layers node showing another Celbound scene: Blender renders that scene at the main scene's
    size (RenderEngine.render), whatever that scene's own Output resolution says, and so does Celbound now.
    It rendered at the other scene's resolution and failed writing the result ("TypeError: expected sequence
    size 12288, got 32000"), leaving the node empty where Cycles fills it (QA)."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene)
bpy.ops.mesh.primitive_uv_sphere_add(location=(0, 0, 1))
other = bpy.data.scenes.new("Other")
other.render.engine = "CELBOUND"
other.render.resolution_x, other.render.resolution_y, other.render.resolution_percentage = 100, 80, 100
other.view_settings.view_transform = "Standard"
other.world = scene.world
other.camera = scene.camera
other.collection.objects.link(scene.camera)
bpy.ops.mesh.primitive_cube_add(location=(0, 0, 1))
cube = bpy.context.active_object
scene.collection.objects.unlink(cube)
other.collection.objects.link(cube)
tree, layers, composite = compositor(scene)
rl2 = tree.nodes.new("CompositorNodeRLayers")
rl2.scene = other
tree.links.new(rl2.outputs["Image"], composite)
render_exr(scene, "composite.exr")
img = read_image("composite.exr")
out["shape"] = img.shape
out["covered"] = int((img[..., 3] > 0).sum())
out["frame"] = img.shape[0] * img.shape[1]
""",
        tmp_path,
    )
    assert out["shape"] == [48, 64, 4]
    assert out["covered"] == out["frame"], out  # the other scene's (opaque) render fills the node


def test_error_in_one_view_layer_keeps_the_others(tmp_path):
    """Two view layers; layer B's Material Override has a bad threshold list (an error, reported). Layer A,
    rendered before it, keeps its image: the blank result of a failed (or cancelled) layer was begun without
    a layer name, i.e. for every layer, and blanked layer A too (QA). The error is the only message: the
    summary a completed layer kept in the result (error_set) was reported as an error too ("Error: Time
    0.21 s | …"); the summary is kept once a frame, by its last layer, where none failed. Layer A failing and
    B rendering likewise."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene)
bpy.ops.mesh.primitive_uv_sphere_add(location=(0, 0, 1))
bpy.ops.mesh.primitive_plane_add(size=10)
scene.view_layers[0].name = "A"
bad = principled_material("Bad", (0.1, 0.8, 0.1))
bad.celbound.band_mode = "THRESHOLDS"
bad.celbound.thresholds = "0.7, 0.3, oops"
scene.view_layers.new("B").material_override = bad
try:
    render_exr(scene, "frame.exr")
except RuntimeError as exc:
    out["error"] = str(exc)
scene.render.image_settings.file_format = "OPEN_EXR"
bpy.data.images["Render Result"].save_render("result.exr", scene=scene)  # the first layer, A
a = read_image("result.exr")
out["layer_a_alpha_max"] = float(a[..., 3].max())
scene.view_layers["B"].material_override, scene.view_layers["A"].material_override = None, bad
try:
    render_exr(scene, "frame.exr")
except RuntimeError as exc:
    out["error_a"] = str(exc)
""",
        tmp_path,
    )
    assert "thresholds" in out.get("error", ""), out
    assert out["layer_a_alpha_max"] == 1.0, out  # layer A's opaque render, not a blank
    for error in (out["error"], out.get("error_a", "")):
        assert "thresholds" in error and "Time" not in error, out
