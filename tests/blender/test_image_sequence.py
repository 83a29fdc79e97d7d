"""Image sequences (export/image_sequence.py), bpy wheel: a flipbook texture shows, at each scene frame, the
file that Blender's Image User picks (Start Frame, Offset, Cyclic or held at the ends: BKE_image_user_frame_get,
which Cycles follows), in an animation render and in a still; the viewport's sync exports again on a frame change; a movie is reported as
not read (drawn magenta), not as a missing file."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy

COLORS = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0)]

SCENE = """
import os
colors = %r
for i, c in enumerate(colors, 1):
    im = bpy.data.images.new(f"gen{i}", 4, 4)
    im.pixels.foreach_set(np.tile(np.array([*c, 1.0], np.float32), 16))
    im.filepath_raw = os.path.abspath(f"flip_{i:03d}.png"); im.file_format = "PNG"; im.save()
    bpy.data.images.remove(im)
scene = new_scene(32, 24)
add_camera(scene, location=(0, 0, 5), target=(0, 0, 0), lens=20)
scene.celbound.bounces = 0; scene.celbound.outline = False
bpy.ops.mesh.primitive_plane_add(size=6)
plane = bpy.context.object
mat = principled_material("Flip", (1, 1, 1)); plane.data.materials.append(mat)
tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
image = bpy.data.images.load(os.path.abspath("flip_001.png")); image.source = "SEQUENCE"
tex.image = image
user = tex.image_user; user.frame_duration = 4; user.frame_start = 1; user.use_auto_refresh = True
mat.node_tree.links.new(tex.outputs["Color"], mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
def shown(result):
    c = np.asarray(result.image[12, 16, :3], np.float64)
    return int(np.argmax([np.dot(c / max(c.max(), 1e-9), np.asarray(k)) - 0.5 * sum(k) for k in colors]))
""" % (COLORS,)


@needs_bpy
def test_a_flipbook_shows_each_frames_file_as_the_image_user_picks(tmp_path):
    out = run_bpy(
        SCENE
        + """
# An animation render (one job, frames 1-3, F12's code path), saved per frame.
scene.frame_start, scene.frame_end = 1, 3
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.filepath = os.path.abspath("anim_####")
bpy.ops.render.render(animation=True)
animation = []
for frame in (1, 2, 3):
    c = read_image(f"anim_{frame:04d}.exr")[12, 16, :3].astype(np.float64)
    animation.append(int(np.argmax([np.dot(c / max(c.max(), 1e-9), np.asarray(k)) - 0.5 * sum(k) for k in colors])))
out["animation"] = animation
frames = {}
for frame in (1, 2, 3, 4, 6):
    scene.frame_set(frame)
    result, _ = core_render(scene)
    frames[frame] = shown(result)
out["plain"] = frames
user.frame_offset = 1; user.use_cyclic = True
cyclic = {}
for frame in (1, 3, 4, 6):
    scene.frame_set(frame)
    result, _ = core_render(scene)
    cyclic[frame] = shown(result)
out["cyclic"] = cyclic
out["warnings"] = cb_engine.last_info["warnings"]
""",
        tmp_path,
    )
    # Held at the ends without Cyclic: frame 6 shows the last file.
    assert out["plain"] == {"1": 0, "2": 1, "3": 2, "4": 3, "6": 3}
    # Cyclic with Offset 1: frame f shows file ((f - 1) mod 4 + 1) + 1; file 5 does not exist (magenta).
    assert out["cyclic"]["1"] == 1 and out["cyclic"]["3"] == 3
    assert out["cyclic"]["6"] == 2  # (6 - 1) mod 4 + 1 = 2, + 1 = file 3
    assert out["animation"] == [0, 1, 2]
    assert not any("no pixels" in w or "sequence" in w for w in out["warnings"]), out["warnings"]


@needs_bpy
def test_the_viewports_sync_exports_again_when_the_frame_changes_a_flipbook(tmp_path):
    out = run_bpy(
        SCENE
        + """
from celbound_blender.sync import BlenderSync, EXPORT
from celbound_blender.export import camera as cb_camera
from celbound_blender.export.settings import frame_of
class SceneUpdate:  # what the depsgraph reports for a frame change: the scene alone
    def __init__(self, scene):
        self.id = scene
        self.is_updated_geometry = self.is_updated_transform = self.is_updated_shading = False
sync = BlenderSync(tracked=True)
view = cb_camera.View.final(scene.camera, frame_of(scene.render))
scene.frame_set(1)
first = sync.export(bpy.context.evaluated_depsgraph_get(), view)
out["level"] = sync.sync_recalc([SceneUpdate(scene)])
scene.frame_set(2)
second = sync.export(bpy.context.evaluated_depsgraph_get(), view)
out["keys"] = [first.materials[0].texture_key, second.materials[0].texture_key]
out["export"] = EXPORT
""",
        tmp_path,
    )
    assert out["level"] == out["export"]
    assert out["keys"][0] != out["keys"][1]


@needs_bpy
def test_a_movie_texture_is_reported_as_not_read(tmp_path):
    out = run_bpy(
        SCENE
        + """
image.source = "MOVIE"
result, desc = core_render(scene)
out["warnings"] = desc.warnings
out["pixel"] = result.image[12, 16, :3].tolist()
""",
        tmp_path,
    )
    assert any("is a movie" in w for w in out["warnings"]), out["warnings"]


@needs_bpy
def test_frame_files_by_blenders_rule_and_frames_read_for_a_render_thread(tmp_path):
    """The frame's file: the last number before the extension (not a digit of '.jp2'), a name without one
    the same file at every frame. A render on another thread (F12 from a window) has the main thread load
    the frame (its queue's timer: drained here by hand, as the window's timer would) and gets its pixels; a
    cancelled wait gives none."""
    out = run_bpy(
        SCENE
        + """
import threading, time
from celbound_blender.export import image_sequence
from celbound_blender.export.material import image_pixels
class Named:
    def __init__(self, path): self.filepath = path; self.library = None
out["jp2"] = os.path.basename(image_sequence.frame_path(Named("/x/mouth_001.jp2"), 3))
out["plain"] = os.path.basename(image_sequence.frame_path(Named("/x/mouth.png"), 7))
out["negative"] = os.path.basename(image_sequence.frame_path(Named("/x/f_0010.png"), -2))
results = {}
def render_thread():
    results["pixels"] = image_pixels(image, user, 3)
    results["cancelled"] = image_pixels(image, user, 2, cancelled=lambda: True)
worker = threading.Thread(target=render_thread); worker.start()
while worker.is_alive():
    if "pixels" in results:
        time.sleep(0.3)  # the cancelled wait gives up before the queue is drained again
    image_sequence._drain(); time.sleep(0.01)
image_sequence._drain()  # what the cancelled wait left runs now, its image removed
out["thread_pixel"] = results["pixels"][0][0, 0, :3].tolist()
out["cancelled"] = results["cancelled"] is None
out["images_left"] = sorted(i.name for i in bpy.data.images)
""",
        tmp_path,
    )
    assert out["jp2"] == "mouth_003.jp2" and out["plain"] == "mouth.png" and out["negative"] == "f_-002.png"
    assert out["thread_pixel"] == [0.0, 0.0, 1.0]  # frame 3: file 3, blue
    assert out["cancelled"]
    assert out["images_left"] == ["flip_001.png"], out  # no frame's image stays behind
