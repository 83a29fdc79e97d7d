"""The one Blender sync (issue #14) through the bpy wheel: F12 and the viewport export through the same
BlenderSync; moving one object re-exports nothing else and only moves that instance in the core scene
(issue #18: the 100-Suzanne scene); editing a mesh reads that mesh alone and gives its instance the new
mesh in the kept core scene; editing a material re-exports that material alone; a changed setting
renders again without an export. Every kept or edited core scene renders exactly as one built afresh."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy

SUZANNES = """
import time
import celbound
from celbound_blender import session as cb_session, sync as cb_sync, viewport
from celbound_blender.export.build import apply_edit, build_scene
scene = new_scene(96, 64)
add_camera(scene, location=(13.5, -40, 25), target=(13.5, 13.5, 0), lens=35)
red = principled_material("Red", (0.8, 0.2, 0.1))
blue = principled_material("Blue", (0.1, 0.3, 0.9))
monkeys = []
for i in range(100):
    bpy.ops.mesh.primitive_monkey_add(location=(3 * (i % 10), 3 * (i // 10), 0))
    ob = bpy.context.object
    ob.data.materials.append(red if i % 2 else blue)
    monkeys.append(ob)
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.3, 0.4))
set_world_color(scene, (0.1, 0.1, 0.12))
settings = celbound.RenderSettings(width=96, height=64, threads=2)

session = viewport.ViewportSession()  # its sync, tracked, without a window
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
core = apply_edit(session.new_edit, None); session.new_edit = None
out["first"] = dict(session.last_export)
bpy.app.handlers.depsgraph_update_post.append(lambda scene, depsgraph: session.update(depsgraph))

def check(name, fn):
    '''Edits, lets the depsgraph report it, applies the session's edit to the kept core scene and compares
    its render with a scene built afresh from the same description.'''
    global core
    fn()
    t0 = time.perf_counter()
    bpy.context.evaluated_depsgraph_get().update()
    t_sync = time.perf_counter() - t0
    edit, session.new_edit = session.new_edit, None
    t0 = time.perf_counter()
    if edit is not None:
        core = apply_edit(edit, core)
    kept = celbound.render(core, settings)
    t_render = time.perf_counter() - t0
    fresh = celbound.render(build_scene(session.desc), settings)
    out[name] = dict(session.last_export, t_sync=t_sync, t_render=t_render,
                     same=bool(np.array_equal(kept.image, fresh.image)
                               and all(np.array_equal(kept.passes[k], fresh.passes[k]) for k in fresh.passes)))

celbound.render(core, settings)
check("move", lambda: setattr(monkeys[42], "location", (14.0, 10.0, 2.0)))
check("move_again", lambda: setattr(monkeys[42], "rotation_euler", (0.3, 0.2, 0.9)))
check("material", lambda: red.node_tree.nodes["Principled BSDF"].inputs["Base Color"].__setattr__("default_value", (0.1, 0.9, 0.1, 1)))
def edit_mesh():
    monkeys[7].data.vertices[0].co.z += 0.5
    monkeys[7].data.update()
check("mesh", edit_mesh)
sun = next(ob for ob in bpy.data.objects if ob.type == "LIGHT")
check("light", lambda: setattr(sun.data, "energy", sun.data.energy * 2.0))
check("world", lambda: set_world_color(scene, (0.3, 0.2, 0.1)))
out["same_object"] = type(session.sync) is cb_sync.BlenderSync and type(cb_session.JobState().sync) is cb_sync.BlenderSync
"""


@needs_bpy
def test_moving_one_of_100_suzannes_reexports_nothing_else(tmp_path):
    out = run_bpy(SUZANNES, tmp_path)
    first, move, again, material, mesh = (out[k] for k in ("first", "move", "move_again", "material", "mesh"))
    light, world = out["light"], out["world"]
    assert first["objects"] == 100 and first["meshes_read"] == 100 and first["meshes_exported"] == 1
    for step in (move, again):  # one instance moved in the kept core scene, nothing read again
        assert step["meshes_read"] == 0 and step["meshes_exported"] == 0 and step["materials_exported"] == 0
        assert step["core"] == "1 moved" and step["instances_moved"] == ["Suzanne.042"], step
        assert step["same"], "the moved core scene renders as one built afresh"
    # A material edit re-exports that material only (the core scene is built again from the kept meshes).
    assert (
        material["materials_exported"] == 1 and material["meshes_read"] == 0 and material["core"] == "rebuilt"
    )
    assert material["same"]
    # A mesh edit reads that object's mesh alone; its instance gets the new mesh in the kept core scene.
    assert mesh["meshes_read"] == 1 and mesh["meshes_exported"] == 1 and mesh["materials_exported"] == 0
    assert mesh["core"] == "1 remeshed" and mesh["instances_remeshed"] == ["Suzanne.007"], mesh
    assert mesh["same"]
    # A light or world edit sets them again in the kept core scene: no mesh read, no rebuild.
    for step in (light, world):
        assert step["meshes_read"] == 0 and step["meshes_exported"] == 0 and step["core"] == "relit", step
        assert step["same"], "the relit core scene renders as one built afresh"
    assert out["same_object"]
    print(
        f"100 Suzannes, one moved: sync {move['t_sync'] * 1000:.1f} ms, edit + render {move['t_render'] * 1000:.1f} ms"
    )
    print(
        f"100 Suzannes, edit + render: light {light['t_render'] * 1000:.1f} ms (relit), material "
        f"{material['t_render'] * 1000:.1f} ms (rebuilt)"
    )


F12 = """
import celbound
from celbound_blender import session as cb_session, sync as cb_sync
calls = []
export = cb_sync.BlenderSync.export
def counted(self, depsgraph, view, progress=None):
    calls.append("viewport" if view.viewport else "f12")
    return export(self, depsgraph, view, progress)
cb_sync.BlenderSync.export = counted
scene = new_scene(96, 64)
add_camera(scene)
red = principled_material("Red", (0.8, 0.2, 0.1))
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(-1.2, 0, 1))
sphere = bpy.context.object
sphere.data.materials.append(red)
bpy.ops.mesh.primitive_cube_add(size=1.2, location=(1.5, 0.5, 0.6))
cube = bpy.context.object
cube.data.materials.append(red)
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.3, 0.4))
bpy.ops.object.light_add(type="POINT", location=(2, -2, 3))
set_world_color(scene, (0.1, 0.1, 0.12))
cube.location = (1.5, 0.5, 0.6); cube.keyframe_insert("location", frame=1)
cube.location = (1.0, 0.0, 1.5); cube.keyframe_insert("location", frame=2)
scene.frame_start, scene.frame_end = 1, 3
infos = []
def post(*_):
    infos.append(dict(cb_engine.last_info["sync"], kept=cb_engine.last_info["scene_kept"]))
bpy.app.handlers.render_post.append(post)
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = "frames/f_"
bpy.ops.render.render(animation=True)  # frame 2: the cube moved; frame 3: nothing did
out["animation"] = infos
# A changed setting in the same job renders again without an export, as a fresh scene would.
from celbound_blender.export.build import apply_edit
state = cb_session.JobState()
from celbound_blender.export.camera import View
from celbound_blender.export.settings import frame_of
dg = bpy.context.evaluated_depsgraph_get()
view = View.final(scene.camera, frame_of(scene.render))
cb_session.prepare_frame(state, dg, view)
scene.celbound.bands = 4
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
desc, core, edit = cb_session.prepare_frame(state, dg, view)
out["setting"] = dict(state.sync.report)
kept = celbound.render(core, desc.settings)
fresh = __import__("bpy_helpers").core_render(scene)[0]
out["setting_same"] = bool(np.array_equal(kept.image, fresh.image))
from celbound_blender import viewport
session = viewport.ViewportSession()
session.export(dg)
out["calls"] = calls
"""


@needs_bpy
def test_f12_goes_through_the_same_sync(tmp_path):
    out = run_bpy(F12, tmp_path)
    first, moved, still = out["animation"]
    assert first["core"] == "rebuilt" and not first["kept"]
    assert moved["core"] == "1 moved" and moved["instances_moved"] == ["Cube"] and moved["kept"]
    assert moved["meshes_exported"] == 0 and still["core"] == "kept" and still["meshes_exported"] == 0
    setting = out["setting"]
    assert setting["settings_changed"] and setting["core"] == "kept" and setting["meshes_exported"] == 0
    assert out["setting_same"]
    assert out["calls"] == ["f12"] * 3 + ["f12", "f12", "viewport"]


SHARP = """
import math
from celbound_blender import viewport
from celbound_blender.export.camera import View
from celbound_blender.sync import BlenderSync
from celbound_blender.export.settings import frame_of
scene = new_scene(64, 48)
add_camera(scene)
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.5, segments=12, ring_count=6)
sphere = bpy.context.object
bpy.ops.object.shade_smooth()
if hasattr(sphere.data, "use_auto_smooth"):  # 3.x/4.0: sharp edges split the normals under Auto Smooth
    sphere.data.use_auto_smooth = True; sphere.data.auto_smooth_angle = math.pi
bpy.ops.object.light_add(type="SUN")
def normals(desc):
    return np.concatenate([desc.meshes[i.mesh].normals for i in desc.instances if i.mesh in desc.meshes])
def fresh_normals():
    return normals(BlenderSync().export(bpy.context.evaluated_depsgraph_get(), View.final(scene.camera, frame_of(scene.render))))
session = viewport.ViewportSession()  # its sync, tracked, without a window
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
bpy.app.handlers.depsgraph_update_post.append(lambda scene, depsgraph: session.update(depsgraph))
smooth = normals(session.desc)
for e in sphere.data.edges:  # Edge › Mark Sharp on every edge
    e.use_edge_sharp = True
sphere.data.update()
bpy.context.evaluated_depsgraph_get().update()
out["viewport"] = float(np.abs(normals(session.desc) - fresh_normals()).max())
out["changed"] = float(np.abs(normals(session.desc) - smooth).max())
bpy.app.handlers.depsgraph_update_post.clear()
if bpy.app.version >= (4, 1, 0):  # sharp edges keyed through geometry nodes, one sync over the frames
    for e in sphere.data.edges:
        e.use_edge_sharp = False
    mod = sphere.modifiers.new("GN", "NODES"); tree = bpy.data.node_groups.new("Sharp", "GeometryNodeTree")
    mod.node_group = tree
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    gi = tree.nodes.new("NodeGroupInput"); go = tree.nodes.new("NodeGroupOutput")
    ss = tree.nodes.new("GeometryNodeSetShadeSmooth"); ss.domain = "EDGE"
    tree.links.new(gi.outputs[0], ss.inputs["Geometry"]); tree.links.new(ss.outputs[0], go.inputs[0])
    sock = ss.inputs["Shade Smooth"]
    sock.default_value = True; sock.keyframe_insert("default_value", frame=1)
    sock.default_value = False; sock.keyframe_insert("default_value", frame=3)
    sync = BlenderSync()
    scene.frame_set(1)
    sync.export(bpy.context.evaluated_depsgraph_get(), View.final(scene.camera, frame_of(scene.render)))
    scene.frame_set(3)
    kept = normals(sync.export(bpy.context.evaluated_depsgraph_get(), View.final(scene.camera, frame_of(scene.render))))
    out["animation"] = float(np.abs(kept - fresh_normals()).max())
"""


@needs_bpy
def test_sharp_edges_reach_the_kept_normals(tmp_path):
    """Edges marked sharp (Mark Sharp in the viewport; 4.1+: Set Shade Smooth on edges keyed in an animation)
    split the normals: the mesh's content key covers them, so the kept sync exports the new normals, as a
    fresh export does (it kept the earlier smooth ones: the key hashed only the faces' smooth flags)."""
    out = run_bpy(SHARP, tmp_path)
    assert out["changed"] > 0.1, out  # marking the edges sharp changes the normals at all
    assert out["viewport"] < 1e-6, out
    assert out.get("animation", 0.0) < 1e-6, out


SAME_NAME = """
import os
from celbound_blender import viewport
lib = os.path.abspath("lib.blend")
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8)  # a library asset that happens to be 'Cube'
bpy.context.object.name = "Cube"; bpy.context.object.data.name = "SphereMesh"
bpy.ops.wm.save_as_mainfile(filepath=lib)
scene = new_scene(64, 48)
add_camera(scene)
bpy.ops.mesh.primitive_cube_add(location=(3.0, 0.0, 0.0)); bpy.context.object.name = "Cube"
with bpy.data.libraries.load(lib, link=True) as (src, dst):
    dst.objects = ["Cube"]
scene.collection.objects.link(dst.objects[0])
bpy.ops.object.light_add(type="POINT", location=(0.0, -3.0, 3.0)); light = bpy.context.object
def meshes(desc):
    return sorted(
        (round(float(i.transform[0, 3]), 2), len(desc.meshes[i.mesh].positions))
        for i in desc.instances if i.mesh in desc.meshes
    )
session = viewport.ViewportSession()  # its sync, tracked, without a window
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
bpy.app.handlers.depsgraph_update_post.append(lambda scene, depsgraph: session.update(depsgraph))
out["names"] = sorted(o.name_full for o in bpy.data.objects if o.type == "MESH")
out["first"] = meshes(session.desc)
light.location.x += 0.5  # a change elsewhere: both cubes' meshes come from the kept map
bpy.context.evaluated_depsgraph_get().update()
out["second"] = meshes(session.desc)
out["exported"] = session.last_export.get("meshes_exported")
"""


@needs_bpy
def test_objects_of_one_name_keep_their_own_meshes(tmp_path):
    """A local 'Cube' and a 'Cube' linked from a library: the viewport's kept map knows objects by a key
    unique to each (session_uid; 3.x: name_full), so after a change elsewhere each keeps its own mesh (keyed
    by name, they shared one entry and swapped meshes)."""
    out = run_bpy(SAME_NAME, tmp_path)
    assert out["names"] == ["Cube", "Cube [lib.blend]"], out
    assert len({n for _, n in out["first"]}) == 2, out
    assert out["second"] == out["first"] and out["exported"] == 0, out


SCENE_UPDATES = """
from celbound_blender import viewport
scene = new_scene(64, 48)
add_camera(scene)
scene.render.film_transparent = False
layer = bpy.context.view_layer
override = principled_material("Override", (0.9, 0.0, 0.0))
props = bpy.data.collections.new("Props"); scene.collection.children.link(props)
bpy.ops.mesh.primitive_uv_sphere_add(location=(0.0, 0.0, 2.0)); sphere = bpy.context.object; sphere.name = "Sphere"
for c in sphere.users_collection:
    c.objects.unlink(sphere)
props.objects.link(sphere)
bpy.ops.mesh.primitive_cube_add(); cube = bpy.context.object; cube.name = "Cube"
cube.data.materials.append(principled_material("Own", (0.1, 0.3, 0.9)))
bpy.ops.object.light_add(type="SUN")
lc = layer.layer_collection.children["Props"]
session = viewport.ViewportSession()  # its sync, tracked, without a window
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
seen = []
def post(scene, depsgraph):
    seen.append(sorted({type(u.id).__name__ for u in depsgraph.updates}))
    session.update(depsgraph)
bpy.app.handlers.depsgraph_update_post.append(post)
def sphere_of(d):
    return next((i for i in d.instances if i.name == "Sphere"), None)
steps = [
    ("override_set", lambda: setattr(layer, "material_override", override),
     lambda d: [m.name for m in d.materials] == ["Override"]),
    ("override_cleared", lambda: setattr(layer, "material_override", None),
     lambda d: "Override" not in [m.name for m in d.materials]),
    ("film_transparent", lambda: setattr(scene.render, "film_transparent", True), lambda d: d.world.transparent),
    ("holdout", lambda: setattr(lc, "holdout", True), lambda d: sphere_of(d).holdout),
    ("indirect_only", lambda: (setattr(lc, "holdout", False), setattr(lc, "indirect_only", True)),
     lambda d: not sphere_of(d).holdout and not sphere_of(d).camera_visible),
    ("material_setting", lambda: setattr(bpy.data.materials["Own"].celbound, "softness", 0.25),
     lambda d: [m.softness for m in d.materials if m.name == "Own"] == [0.25]),
    ("object_setting", lambda: setattr(cube.celbound, "outline_width", 3.0),
     lambda d: [i.outline_width for i in d.instances if i.name == "Cube"] == [3.0]),
    ("exclude", lambda: setattr(lc, "exclude", True), lambda d: sphere_of(d) is None),
    ("hide_set", lambda: cube.hide_set(True), lambda d: all(i.name != "Cube" for i in d.instances)),
]
for name, change, check in steps:
    seen.clear()
    change()
    bpy.context.evaluated_depsgraph_get().update()
    out[name] = dict(ok=bool(check(session.desc)), updates=list(seen), meshes_read=session.last_export.get("meshes_read"))
"""


@needs_bpy
def test_scene_only_updates_reach_the_viewport(tmp_path):
    """Edits that the depsgraph reports as an update of the Scene alone — the view layer's Material Override
    set and cleared, Film › Transparent, a collection's Holdout and Indirect Only, an object hidden with the
    eye icon (hide_set), a collection excluded — are exported by the viewport's sync (they only rendered the
    kept scene again: the viewport showed the old one until another edit); the kept meshes are not read."""
    out = run_bpy(SCENE_UPDATES, tmp_path)
    names = (
        "override_set",
        "override_cleared",
        "film_transparent",
        "holdout",
        "indirect_only",
        "hide_set",
        "exclude",
    )
    for name in names:
        assert out[name]["ok"], (name, out)
        assert out[name]["meshes_read"] == 0, (name, out)
    # Celbound's own material and object settings set from Python: Blender tags no datablock for a script's
    # property, so the viewport kept the old export until something else changed (their update functions
    # tag them now).
    assert out["material_setting"]["ok"] and out["object_setting"]["ok"], out
    print({name: out[name]["updates"] for name in names})
