"""Stereoscopy (Render > Stereoscopy: Stereo 3D, Multi-View): every view Blender asks for rendered from its
own camera into its own view of the render result, as Cycles renders them (bpy 4.5, fresh processes)."""

from __future__ import annotations

from .conftest import mask_iou, needs_bpy, run_bpy

pytestmark = needs_bpy

STEREO_SCENE = """
import glob
import os
import shutil
scene = new_scene(96, 54)
cam = add_camera(scene, location=(0, -6, 1), target=(0, 0, 1), lens=35)
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.2, 0.5))
bpy.context.object.data.energy = 3.0
bpy.ops.mesh.primitive_monkey_add(location=(0, 0, 1))
bpy.ops.mesh.primitive_cube_add(location=(1.5, 2, 1))
scene.render.film_transparent = True
r = scene.render
r.use_multiview = True
r.views_format = "STEREO_3D"
cam.data.stereo.interocular_distance = 0.3  # exaggerated, so that the eyes clearly differ

def render_views(name, engine="CELBOUND"):
    '''Renders the scene with ``engine`` to a 16-bit RGBA PNG per view ({name}_L.png, ...; Blender's EXRs
    of views are multi-view files, which bpy cannot read back); {view suffix: (H, W, 4)}.'''
    scene.render.engine = engine
    if engine == "CYCLES":  # as render_cycles_reference, 4 samples
        c = scene.cycles
        c.device, c.samples, c.use_denoising, c.max_bounces = "CPU", 4, False, 0
        c.filter_width, c.pixel_filter_type = 0.01, "BOX"
    settings = scene.render.image_settings
    settings.file_format, settings.color_depth, settings.color_mode = "PNG", "16", "RGBA"
    settings.views_format = "INDIVIDUAL"
    scene.render.filepath = os.path.abspath(f"{name}.png")  # bpy 5.0 failed to save views to a relative one
    bpy.ops.render.render(write_still=True)
    scene.render.engine = "CELBOUND"
    images = {}
    for path in sorted(glob.glob(f"{name}_*.png")):
        # A file named as a view (..._L.png) may load as the stereo pair: read a copy of each.
        shutil.copy(path, f"{path[:-4]}-copy.png")
        images[path[len(name) + 1 : -4]] = read_image(f"{path[:-4]}-copy.png")
    return images


def masks(images):
    return {k: (v[..., 3] > 0.5).tolist() for k, v in images.items()}
"""


def test_stereo_eyes_match_cycles(tmp_path):
    """Each eye's silhouette against Cycles' same eye, for off-axis (pivot left) and toe-in (pivot centre)
    convergence; the eyes differ from one another."""
    out = run_bpy(
        STEREO_SCENE
        + """
for mode, pivot in (("OFFAXIS", "LEFT"), ("TOE", "CENTER")):
    cam.data.stereo.convergence_mode, cam.data.stereo.pivot = mode, pivot
    out[mode] = {"celbound": masks(render_views(f"cb_{mode}")), "cycles": masks(render_views(f"cy_{mode}", "CYCLES"))}
    out[mode]["views"] = cb_engine.last_info.get("views")
""",
        tmp_path,
    )
    for mode in ("OFFAXIS", "TOE"):
        cb, cy = out[mode]["celbound"], out[mode]["cycles"]
        assert sorted(cb) == sorted(cy) == ["L", "R"], mode
        assert out[mode]["views"] == ["left", "right"]
        for eye in "LR":
            assert mask_iou(cb[eye], cy[eye]) >= 0.95, (mode, eye, mask_iou(cb[eye], cy[eye]))
        assert mask_iou(cb["L"], cb["R"]) < 0.9, mode  # the eyes differ ...
        assert mask_iou(cb["L"], cy["R"]) < mask_iou(cb["L"], cy["L"]) - 0.05  # ... as Cycles' do


def test_stereo_eyes_with_a_render_border_match_cycles(tmp_path):
    """A render border, cropped or not: each eye is framed for the whole frame and the border cut from it, as
    without stereoscopy (each eye was framed for an image of the border's size: zoomed and shifted, IoU ~0.7
    against Cycles' same eye)."""
    out = run_bpy(
        STEREO_SCENE
        + """
r.use_border = True
r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.2, 0.7, 0.2, 0.9
for crop in (True, False):
    r.use_crop_to_border = crop
    out[str(crop)] = {"celbound": masks(render_views(f"cb_{crop}")), "cycles": masks(render_views(f"cy_{crop}", "CYCLES"))}
""",
        tmp_path,
    )
    for crop in ("True", "False"):
        cb, cy = out[crop]["celbound"], out[crop]["cycles"]
        assert sorted(cb) == sorted(cy) == ["L", "R"], crop
        for eye in "LR":
            assert mask_iou(cb[eye], cy[eye]) >= 0.95, (crop, eye, mask_iou(cb[eye], cy[eye]))


def test_each_view_renders_as_its_own_camera_with_its_passes(tmp_path):
    """The right eye (off-axis, pivot left: the camera moved by the interocular distance along its x, the
    lens shifted towards the left eye's convergence plane) renders as a mono render from a camera placed
    there, pass by pass, although its scene is the left eye's kept one; a view whose box is unticked is not
    rendered; Multi-View renders each view through its suffixed camera."""
    out = run_bpy(
        STEREO_SCENE
        + """
from celbound_blender import compat as cb_compat
written = {}  # view -> {pass: pixels}, as the engine's final write_result of each view writes them
writing = []
original_write_pass = cb_compat.write_pass
def spy_write_pass(render_pass, pixels):
    if writing:  # not the render window's tiles (only the colour, while the view renders)
        written.setdefault(writing[-1], {})[render_pass.name] = np.array(pixels)
    original_write_pass(render_pass, pixels)
cb_compat.write_pass = spy_write_pass
original_write_result = cb_engine.result.write_result
def spy_write_result(engine, res, w, h, layer="", view=""):
    writing.append(view)
    try:
        original_write_result(engine, res, w, h, layer, view)
    finally:
        writing.pop()
cb_engine.result.write_result = spy_write_result

def passes_by_view():
    by_view = dict(written)
    written.clear()
    return by_view

stereo = render_views("stereo")
stereo_passes = passes_by_view()
out["stereo_summary"] = cb_engine.last_info.get("views"), list(cb_engine.last_info.get("view_stats", {}))
s = cam.data.stereo
shift = -(s.interocular_distance / cam.data.sensor_width) * (cam.data.lens / s.convergence_distance)
right = bpy.data.objects.new("Right", cam.data.copy())
scene.collection.objects.link(right)
right.matrix_world = cam.matrix_world @ __import__("mathutils").Matrix.Translation((s.interocular_distance, 0, 0))
right.data.shift_x += shift
r.use_multiview = False
scene.camera = right
mono = render_views("mono")
mono_passes = passes_by_view()
out["mono_views"] = sorted(mono_passes), "views" in cb_engine.last_info
mono_image = read_image("mono.png")
out["files_differ_px"] = int((np.abs(stereo["R"] - mono_image).max(-1) > 1e-3).sum())
out["eyes_differ_px"] = int((np.abs(stereo["R"] - stereo["L"]).max(-1) > 1e-3).sum())
out["passes"] = {}
for name, pixels in mono_passes[""].items():
    left, rightp = stereo_passes["left"][name], stereo_passes["right"][name]
    out["passes"][name] = (
        int((np.abs(rightp - pixels) > 1e-4).any(-1).sum()), int((np.abs(left - pixels) > 1e-4).any(-1).sum())
    )

# A view unticked in the Stereoscopy panel is not rendered.
r.use_multiview = True
scene.camera = cam
r.views["left"].use = False
only_right = render_views("right_only")
right_only_passes = passes_by_view()
out["right_only"] = sorted(only_right), cb_engine.last_info.get("views"), sorted(right_only_passes)
out["right_only_diff"] = max(
    float(np.abs(np.nan_to_num(p - stereo_passes["right"][k])).max()) for k, p in right_only_passes["right"].items()
)
r.views["left"].use = True

# Multi-View: a custom view through its suffixed camera ("Camera_L" -> "Camera_C"), left unticked.
r.views_format = "MULTIVIEW"
cam.name = "Camera_L"
view_c = r.views.new("centre")
view_c.camera_suffix, view_c.file_suffix = "_C", "_C"
r.views["left"].use = False
r.views["right"].use = False
centre = right.copy()
centre.name = "Camera_C"
scene.collection.objects.link(centre)
multi = render_views("multi")
out["multi"] = sorted(multi), cb_engine.last_info.get("views")
out["multi_diff"] = float(np.abs(multi["C"] - mono_image).max()) if "C" in multi else None
""",
        tmp_path,
    )
    assert out["stereo_summary"] == [["left", "right"], ["left", "right"]]
    assert out["mono_views"] == [[""], False]
    assert out["eyes_differ_px"] > 300
    assert out["files_differ_px"] <= 5  # the same camera up to float rounding
    assert set(out["passes"]) >= {"Combined", "Depth", "Normal", "CelBand", "Outline"}
    for name, (right_differ, left_differ) in out["passes"].items():
        assert right_differ <= 5, (name, right_differ)
        assert left_differ > 100, (name, left_differ)
    assert out["right_only"] == [["R"], ["right"], ["right"]]
    assert out["right_only_diff"] == 0.0
    assert out["multi"] == [["C"], ["centre"]]
    assert out["multi_diff"] is not None and out["multi_diff"] < 1e-3


def test_without_multiview_nothing_changes(tmp_path):
    """Stereoscopy off (its settings left as an artist leaves them): one render through the scene's camera,
    the core's own image bit for bit, written without a view name, and nothing of the views asked."""
    out = run_bpy(
        STEREO_SCENE
        + """
r.use_multiview = False
from celbound_blender import result as cb_result
calls = []
original = cb_result.write_result
def spy(engine, res, w, h, layer=""):  # the signature write_result was called with before Stereoscopy
    calls.append(layer)
    original(engine, res, w, h, layer)
cb_result.write_result = spy
render_exr(scene, "mono.exr")
direct, desc = core_render(scene)
out["files"] = sorted(glob.glob("mono*"))
out["max_diff"] = float(np.abs(read_image("mono.exr") - direct.image).max())
out["calls"] = calls
out["info"] = sorted(k for k in cb_engine.last_info if k.startswith("view"))
""",
        tmp_path,
    )
    assert out["files"] == ["mono.exr"]  # one file, no view suffix
    assert out["max_diff"] == 0.0
    assert out["calls"] == ["ViewLayer"]
    assert out["info"] == []


def test_one_export_per_frame_and_esc_during_the_right_eye(tmp_path):
    """Both eyes come from one export (and one core scene); Esc while the right eye renders keeps the left
    eye as rendered."""
    out = run_bpy(
        STEREO_SCENE
        + """
from celbound_blender import session as cb_session
exports = []
original_prepare = cb_session.prepare_frame
def spy_prepare(*args, **kwargs):
    exports.append(1)
    return original_prepare(*args, **kwargs)
cb_session.prepare_frame = spy_prepare
full = render_views("full")
out["exports"] = len(exports)
out["views"] = cb_engine.last_info.get("views")

views_written = []
original_write_result = cb_engine.result.write_result
def spy_write_result(engine, res, w, h, layer="", view=""):
    views_written.append(view)
    original_write_result(engine, res, w, h, layer, view)
cb_engine.result.write_result = spy_write_result
cb_engine.CelboundRenderEngine.cancel_requested = lambda self: bool(views_written)  # Esc after the left eye
kept = render_views("cancelled")  # Blender saves what the render result holds
out["written"] = list(views_written)
out["info"] = {k: v for k, v in cb_engine.last_info.items() if k in ("cancelled", "view", "views")}
out["left_kept"] = float(np.abs(kept["L"] - full["L"]).max())
out["right_alpha"] = float(kept["R"][..., 3].max())
""",
        tmp_path,
    )
    assert out["exports"] == 1 and out["views"] == ["left", "right"]
    assert out["written"] == ["left"]
    assert out["info"] == {"cancelled": True, "view": "right", "views": ["left", "right"]}
    assert out["left_kept"] == 0.0
    assert out["right_alpha"] == 0.0
