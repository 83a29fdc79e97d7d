"""Scenes built the way an artist builds them, which once rendered wrongly (bpy wheel, Blender 4.5): objects
scaled to zero (flat, or hidden so), scaled cameras, faces whose material slot is past the last one, and
text, curve and metaball objects (whose geometry the depsgraph yields twice). Each compares what Celbound
draws with what Blender draws (Workbench's object silhouettes) or with the geometry Blender counts."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

# Workbench's silhouette of every object: flat colours, no lighting, one object colour each.
SILHOUETTES = """
def workbench_alpha(scene):
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "FLAT"
    scene.render.film_transparent = True
    render_exr(scene, "wb.exr")
    scene.render.engine = "CELBOUND"
    scene.render.film_transparent = False
    return read_image("wb.exr")[..., 3] > 0.5

def mask_iou(a, b):
    return float((a & b).sum() / max(1, (a | b).sum()))

def framed_scene():  # a cube and a sphere under a sun, 120 x 80, for the framing tests
    scene = new_scene(120, 80)
    bpy.ops.mesh.primitive_cube_add(location=(-2.0, 0.0, 0.0))
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.5, 0.0, 0.5), radius=0.8)
    bpy.ops.object.light_add(type="SUN")
    return scene

def silhouette_iou(scene):  # how well Celbound's object pixels cover Workbench's silhouettes
    result, _ = core_render(scene)
    return mask_iou(result.passes["object"] >= 0, workbench_alpha(scene))
"""


@needs_bpy
def test_objects_scaled_to_zero_render_as_blender_draws_them(tmp_path):
    """A cube scaled (1, 0, 1) is a flat square in Blender, one scaled 0 is hidden; both used to fail the
    whole render (the core cannot invert their transforms). A cube turned under a parent squashed to 1e-4
    along the view is a shear the core refuses (float rays in its object space would lose their precision):
    it goes in in world space too. Moving an object to zero scale in a kept scene (an animation keyed to 0)
    rebuilds it the same way."""
    out = run_bpy(
        SILHOUETTES
        + """
scene = new_scene(120, 80)
add_camera(scene, location=(0.0, -9.0, 0.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_cube_add(location=(-2.0, 0.0, 0.0)); flat = bpy.context.object; flat.scale = (1.0, 0.0, 1.0)
bpy.ops.mesh.primitive_cube_add(location=(2.0, 0.0, 0.0)); gone = bpy.context.object; gone.scale = (0.0, 0.0, 0.0)
bpy.ops.mesh.primitive_uv_sphere_add(location=(2.0, 0.0, 0.0), radius=0.8)
bpy.ops.object.empty_add(location=(0.0, 0.0, 2.0)); squash = bpy.context.object; squash.scale = (1.0, 1e-4, 1.0)
bpy.ops.mesh.primitive_cube_add(size=1.0); sheared = bpy.context.object
sheared.parent = squash; sheared.rotation_euler = (0.0, 0.0, 0.785)
bpy.ops.object.light_add(type="SUN")
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
from celbound_blender.export.build import build_scene
out["flattened"] = len(build_scene(desc).flattened)
covered = result.passes["object"] >= 0
wb = workbench_alpha(scene)
out["iou"] = mask_iou(covered, wb)
out["covered"] = int(covered.sum())

import celbound
from celbound_blender import viewport
from celbound_blender.export.build import apply_edit, build_scene
settings = celbound.RenderSettings(width=120, height=80, threads=2)
session = viewport.ViewportSession()
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
flat.scale = (1.0, 1.0, 1.0)
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
core = apply_edit(session.new_edit, None); session.new_edit = None
bpy.app.handlers.depsgraph_update_post.append(lambda scene, depsgraph: session.update(depsgraph))
sames = []
for scale in ((1.0, 0.0, 1.0), (1.0, 0.5, 1.0), (0.0, 0.0, 0.0)):
    flat.scale = scale
    bpy.context.evaluated_depsgraph_get().update()
    edit, session.new_edit = session.new_edit, None
    if edit is not None:
        core = apply_edit(edit, core)
    kept = celbound.render(core, settings)
    fresh = celbound.render(build_scene(session.desc), settings)
    sames.append(bool(np.array_equal(kept.image, fresh.image)))
out["sames"] = sames
""",
        tmp_path,
    )
    assert out["warnings"] == [], out
    assert out["flattened"] == 3, out  # the two scaled to zero and the sheared one
    assert out["covered"] > 500, out
    assert out["iou"] > 0.97, out
    assert out["sames"] == [True, True, True], out


@needs_bpy
def test_non_finite_attributes_spoil_corners_not_the_render(tmp_path):
    """A NaN UV, vertex colour or texel (an importer's, an EXR bake's) spoils a corner or a texel in Cycles,
    not the object or the frame: they take 0 with a warning naming them, and the cube is drawn. A light with
    a NaN radius is skipped with a warning naming it; a camera with a NaN lens fails naming the camera."""
    out = run_bpy(
        SILHOUETTES
        + """
nan = float("nan")
scene = new_scene(120, 80)
add_camera(scene, location=(0.0, -9.0, 0.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_cube_add(location=(-1.5, 0.0, 0.0)); cube = bpy.context.object
cube.data.uv_layers[0].data[0].uv = (nan, 0.5)
colors = cube.data.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
colors.data[0].color = (nan, 0.0, 0.0, 1.0)
mat = bpy.data.materials.new("Painted"); mat.use_nodes = True; cube.data.materials.append(mat)
nt = mat.node_tree; bsdf = nt.nodes["Principled BSDF"]
image = bpy.data.images.new("paint", 8, 8, float_buffer=True)
px = np.full((8, 8, 4), 0.5, np.float32); px[3, 3, 0] = nan
image.pixels[:] = px.ravel()
tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = image
vc = nt.nodes.new("ShaderNodeVertexColor"); vc.layer_name = "Col"
mix = nt.nodes.new("ShaderNodeMix"); mix.data_type = "RGBA"; mix.blend_type = "MULTIPLY"
mix.inputs["Factor"].default_value = 1.0
nt.links.new(tex.outputs["Color"], mix.inputs[6]); nt.links.new(vc.outputs["Color"], mix.inputs[7])
nt.links.new(mix.outputs[2], bsdf.inputs["Base Color"])
bpy.ops.mesh.primitive_uv_sphere_add(location=(1.5, 0.0, 0.0), radius=0.8)
bpy.ops.object.light_add(type="SUN")
bpy.ops.object.light_add(type="POINT", location=(0.0, -3.0, 2.0)); bpy.context.object.data.shadow_soft_size = nan
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
covered = result.passes["object"] >= 0
out["iou"] = mask_iou(covered, workbench_alpha(scene))
out["finite"] = bool(np.all(np.isfinite(result.image)))
scene.camera.data.lens = nan
try:
    core_render(scene)
    out["lens"] = "rendered"
except Exception as exc:
    out["lens"] = str(exc)
""",
        tmp_path,
    )
    text = " | ".join(out["warnings"])
    assert "1 of 24 corners' UV coordinates ('UVMap') are not finite: 0 there" in text, out
    assert "corners' vertex colours are not finite: 0 there" in text, out
    assert "image 'paint': 1 of its 64 texels are not finite: 0 there" in text, out
    assert "light 'Point' skipped: its radius nan is not finite" in text, out
    assert out["iou"] > 0.95 and out["finite"], out  # silhouette edges at 120 x 80; without the cube ~0.5
    assert "camera 'Camera'" in out["lens"] and "not finite" in out["lens"], out


@needs_bpy
def test_a_scaled_camera_frames_the_scene_as_blender_does(tmp_path):
    """Blender ignores a camera's scale (orthographic or perspective, uniform or not)."""
    out = run_bpy(
        SILHOUETTES
        + """
scene = framed_scene()
cam = add_camera(scene, location=(0.0, -9.0, 2.0), target=(0.0, 0.0, 0.0), lens=35)
ious = {}
for kind, scale in (("persp", (1.0, 2.0, 1.0)), ("ortho", (2.0, 2.0, 2.0))):
    if kind == "ortho":
        cam.data.type = "ORTHO"; cam.data.ortho_scale = 7.0
    cam.scale = scale
    ious[kind] = silhouette_iou(scene)
out["ious"] = ious
""",
        tmp_path,
    )
    assert all(v > 0.97 for v in out["ious"].values()), out


@needs_bpy
def test_a_light_or_a_mesh_as_the_scene_camera_frames_the_scene_as_blender_does(tmp_path):
    """Any object can be the scene's camera (Blender looks through a spot light with a lens from its spot
    size, through other objects with 35 mm): it was refused."""
    out = run_bpy(
        SILHOUETTES
        + """
scene = framed_scene()
spot = bpy.data.lights.new("Spot", "SPOT"); spot.spot_size = 1.2
looking = {"spot": bpy.data.objects.new("Spot", spot), "empty": bpy.data.objects.new("Eye", None)}
ious = {}
for kind, ob in looking.items():
    scene.collection.objects.link(ob)
    ob.location = (0.0, -9.0, 2.0); ob.rotation_euler = (math.radians(78.0), 0.0, 0.0)
    scene.camera = ob
    ious[kind] = silhouette_iou(scene)
out["ious"] = ious
""",
        tmp_path,
    )
    # The lens matters: the spot's (16 / tan(spot_size / 2), about 23 mm) draws the objects at 0.44 times the
    # area of 35 mm's. Workbench's anti-aliased edges, taken at alpha 0.5, are a few tenths of a pixel in.
    assert all(v > 0.95 for v in out["ious"].values()), out


@needs_bpy
def test_faces_past_the_last_material_slot_take_the_last(tmp_path):
    """A face whose material index is past the object's slots (a Boolean's cutter faces, slots removed after
    assigning) renders with the last slot's material, as Blender renders it, not the default white."""
    out = run_bpy(
        """
scene = new_scene(96, 64)
add_camera(scene, location=(0.0, -7.0, 4.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_cube_add()
ob = bpy.context.object
ob.data.materials.append(principled_material("Red", (0.9, 0.05, 0.05)))
ob.data.materials.append(principled_material("Blue", (0.05, 0.05, 0.9)))
for i, p in enumerate(ob.data.polygons):
    p.material_index = 0 if i < 2 else 5
bpy.ops.object.light_add(type="SUN", rotation=(0.5, 0.3, 0.2))
result, desc = core_render(scene)
mesh = desc.meshes[desc.instances[0].mesh]
out["indices"] = sorted(set(mesh.material_indices.tolist()))
px = result.image[..., :3][result.passes["object"] >= 0]
out["whiteish"] = int(((px.min(axis=-1) > 0.3)).sum())
out["blue"] = int(((px[:, 2] > 2 * px[:, 0]) & (px[:, 2] > 2 * px[:, 1])).sum())
""",
        tmp_path,
    )
    assert out["indices"] == [0, 1], out
    assert out["whiteish"] == 0 and out["blue"] > 200, out


@needs_bpy
def test_text_curve_and_metaball_geometry_is_exported_once(tmp_path):
    """Blender yields a text, curve or metaball object and, beside it, a mesh instance of its own evaluated
    geometry: Celbound draws it once (a half-transparent text was composited over itself) — and once per
    collection instance of it (there both come with the instancing Empty as their parent)."""
    out = run_bpy(
        """
scene = new_scene(96, 64)
add_camera(scene, location=(0.0, -12.0, 6.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.object.text_add(location=(-3.0, 0.0, 0.0)); objects = [bpy.context.object]
bpy.ops.curve.primitive_bezier_circle_add(location=(2.0, 0.0, 0.0)); objects.append(bpy.context.object)
objects[-1].data.bevel_depth = 0.2
bpy.ops.object.metaball_add(type="BALL", location=(0.0, 2.0, 0.0)); objects.append(bpy.context.object)
dg = bpy.context.evaluated_depsgraph_get()
blender = 0
for original in objects:
    ob = original.evaluated_get(dg)
    mesh = ob.to_mesh(); mesh.calc_loop_triangles(); blender += len(mesh.loop_triangles); ob.to_mesh_clear()
out["blender"] = blender
result, desc = core_render(scene)
out["celbound"] = int(result.stats["triangles_instanced"])
out["instances"] = sorted(i.name for i in desc.instances)
# The text and the curve in a collection, excluded, shown by two collection instances.
source = bpy.data.collections.new("Source"); scene.collection.children.link(source)
for ob in objects[:2]:
    scene.collection.objects.unlink(ob); source.objects.link(ob)
bpy.context.view_layer.layer_collection.children["Source"].exclude = True
for name, x in (("A", 0.0), ("B", 4.0)):
    empty = bpy.data.objects.new(name, None); empty.location.x = x
    empty.instance_type = "COLLECTION"; empty.instance_collection = source
    scene.collection.objects.link(empty)
dg = bpy.context.evaluated_depsgraph_get()
shown = 0
for original in objects[:2]:
    ob = original.evaluated_get(dg)
    mesh = ob.to_mesh(); mesh.calc_loop_triangles(); shown += len(mesh.loop_triangles); ob.to_mesh_clear()
out["instanced_blender"] = 2 * shown + out["blender"] - shown  # two instances of each, the metaball as before
result, desc = core_render(scene)
out["instanced_celbound"] = int(result.stats["triangles_instanced"])
out["instanced_names"] = sorted(i.name for i in desc.instances)
""",
        tmp_path,
    )
    assert out["celbound"] == out["blender"] > 0, out
    assert len(out["instances"]) == 3, out
    assert out["instanced_celbound"] == out["instanced_blender"], out
    assert len(out["instanced_names"]) == 5, out  # A/Text, A/BézierCircle, B/…, and the metaball


@needs_bpy
def test_an_object_hidden_from_the_camera_still_casts_its_shadow(tmp_path):
    """Visible To › Camera off: the camera sees through the object, its shadow stays (as in Cycles); with
    Casts Shadows off as well it leaves no trace."""
    out = run_bpy(
        """
scene = new_scene(96, 64)
add_camera(scene, location=(0.0, -8.0, 5.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_plane_add(size=8.0)
bpy.ops.mesh.primitive_cube_add(location=(0.0, 0.0, 1.5), size=1.2); cube = bpy.context.object
bpy.ops.object.light_add(type="SUN", rotation=(0.3, 0.2, 0.0)); bpy.context.object.data.energy = 4.0
scene.celbound.bounces = 0
seen, _ = core_render(scene)
cube.visible_camera = False
hidden, desc = core_render(scene)
cube.visible_shadow = False
gone, _ = core_render(scene)
out["camera_visible"] = sorted(i.camera_visible for i in desc.instances)
objects = lambda r: sorted(set(r.passes["object"].ravel().tolist()) - {-1})
out["objects"] = [objects(seen), objects(hidden)]
out["shadowed"] = [int((r.passes["band"] == 0).sum()) for r in (seen, hidden, gone)]
""",
        tmp_path,
    )
    assert out["camera_visible"] == [False, True], out
    assert len(out["objects"][0]) == 2 and len(out["objects"][1]) == 1, out
    seen, hidden, gone = out["shadowed"]
    assert hidden > 50 and gone < hidden / 4, out


@needs_bpy
def test_mix_shader_factor_render_uv_map_and_linked_world_colour(tmp_path):
    """A Mix Shader's factor mixes the colours of the two diffuse BSDFs it mixes (Fac 0: Shader 1's, as
    Blender shows it; test_color_nodes.py checks the mix against Cycles); the UV map marked for rendering is the one used, not the one active for editing; a world
    colour from a texture is reported, not silently replaced."""
    out = run_bpy(
        """
scene = new_scene(32, 32)
add_camera(scene, location=(0.0, 0.0, 6.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_plane_add(size=4.0)
plane = bpy.context.object
mat = bpy.data.materials.new("Mix"); mat.use_nodes = True
nodes, links = mat.node_tree.nodes, mat.node_tree.links
principled = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
principled.inputs["Base Color"].default_value = (0.9, 0.05, 0.05, 1.0)
diffuse = nodes.new("ShaderNodeBsdfDiffuse"); diffuse.inputs["Color"].default_value = (0.05, 0.9, 0.05, 1.0)
mix = nodes.new("ShaderNodeMixShader")
links.new(diffuse.outputs[0], mix.inputs[1]); links.new(principled.outputs[0], mix.inputs[2])
output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL"); links.new(mix.outputs[0], output.inputs["Surface"])
plane.data.materials.append(mat)
colours = {}
for fac in (0.0, 0.3, 0.7, 1.0):
    mix.inputs[0].default_value = fac
    desc, _, _, _ = export(scene)
    colours[fac] = list(desc.materials[desc.instances[0].materials[0]].base_color)
out["colours"] = colours
second = plane.data.uv_layers.new(name="UV2")
for d in second.data:
    d.uv = (0.25, 0.75)
plane.data.uv_layers.active = second
plane.data.uv_layers["UVMap"].active_render = True
desc, _, _, _ = export(scene)
uvs = desc.meshes[desc.instances[0].mesh].uvs
out["uv_spread"] = float(uvs.max() - uvs.min())
scene.world.use_nodes = True
tree = scene.world.node_tree
sky = tree.nodes.new("ShaderNodeTexSky")
tree.links.new(sky.outputs[0], next(n for n in tree.nodes if n.type == "BACKGROUND").inputs["Color"])
desc, _, _, _ = export(scene)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    colours = {float(k): v for k, v in out["colours"].items()}
    green, red = [0.05, 0.9, 0.05], [0.9, 0.05, 0.05]
    for fac in (0.0, 0.3, 0.7, 1.0):
        want = [(1.0 - fac) * g + fac * r for g, r in zip(green, red)]
        assert max(abs(a - b) for a, b in zip(colours[fac], want)) < 1e-3, (fac, colours)
    assert out["uv_spread"] > 0.5, out  # UVMap's 0..1 square, not UV2's single point
    assert any("Background" in w and "not followed" in w for w in out["warnings"]), out


@needs_bpy
def test_render_jobs_end_after_a_file_is_loaded(tmp_path):
    """The handler that frees F12 jobs survives loading a file (Blender drops handlers not marked
    persistent), so a render after File › Open frees its core scene as the first one did."""
    out = run_bpy(
        """
import os
from celbound_blender import session
scene = new_scene(16, 16)
add_camera(scene)
bpy.ops.mesh.primitive_cube_add()
render_exr(scene, "a.exr")
out["after_first"] = len(session._jobs)
path = os.path.abspath("shot.blend")
bpy.ops.wm.save_as_mainfile(filepath=path)
bpy.ops.wm.open_mainfile(filepath=path)
out["registered"] = session.end_jobs in bpy.app.handlers.render_complete
render_exr(bpy.context.scene, "b.exr")
out["after_second"] = len(session._jobs)
""",
        tmp_path,
    )
    assert out == {"after_first": 0, "registered": True, "after_second": 0}, out


@needs_bpy
def test_a_negative_light_is_skipped_with_a_warning(tmp_path):
    """A light of negative power (EEVEE and Cycles subtract its light) used to fail the whole render (the
    core refuses it); it is left out, named in the report, and the image is the scene's without it. So is one
    whose power passes float's range."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
bpy.ops.mesh.primitive_plane_add(size=10.0)
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0.0, 0.0, 1.0))
sun = bpy.data.lights.new("Sun", "SUN"); sun.energy = 3.0
scene.collection.objects.link(bpy.data.objects.new("Sun", sun))
add_camera(scene)
alone, _ = core_render(scene)
dark = bpy.data.lights.new("Dark", "POINT"); dark.energy = -500.0
ob = bpy.data.objects.new("Dark", dark); ob.location = (1.0, -1.0, 2.0); scene.collection.objects.link(ob)
# A light whose power passes float's range (an Emission node's Strength of 1e30 on 1e30 W): the core
# refuses it (it used to give NaN pixels); skipped and named too.
huge = bpy.data.lights.new("Huge", "POINT"); huge.energy = 1e30; huge.use_nodes = True
next(n for n in huge.node_tree.nodes if n.type == "EMISSION").inputs["Strength"].default_value = 1e30
ob = bpy.data.objects.new("Huge", huge); ob.location = (-1.0, 1.0, 2.0); scene.collection.objects.link(ob)
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
out["lights"] = len(desc.lights)
out["same"] = bool(np.array_equal(result.image, alone.image))
""",
        tmp_path,
    )
    assert out["lights"] == 1 and out["same"], out
    assert any("'Dark' skipped" in w and "negative" in w for w in out["warnings"]), out
    assert any("'Huge' skipped" in w and "float's range" in w for w in out["warnings"]), out


@needs_bpy
def test_lights_scaled_to_zero_along_z_render_as_cycles(tmp_path):
    """A light object scaled to zero along Z (flattened, or keyed to 0 to switch it off) failed the whole
    render with the core's unnamed "light: direction must be finite and non-zero". A point light has no
    direction: it lights as unscaled (Cycles); a sun or area light shines along no direction and Cycles' emits
    nothing (measured, 4.5): it is skipped, named in the report, and the image is the scene's without it."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
bpy.ops.mesh.primitive_plane_add(size=10.0)
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0.0, 0.0, 1.0))
add_camera(scene)
point = bpy.data.lights.new("Point", "POINT"); point.energy = 500.0
ob = bpy.data.objects.new("Point", point); ob.location = (1.0, -1.0, 3.0); scene.collection.objects.link(ob)
alone, _ = core_render(scene)
ob.scale = (1.0, 1.0, 0.0)
flat, desc = core_render(scene)
out["point_same"] = bool(np.array_equal(flat.image, alone.image))
out["point_warnings"] = list(desc.warnings)
for kind in ("SUN", "AREA"):
    light = bpy.data.lights.new("Flat" + kind, kind)
    lob = bpy.data.objects.new("Flat" + kind, light); lob.location = (0.0, 0.0, 4.0); lob.scale = (2.0, 2.0, 0.0)
    scene.collection.objects.link(lob)
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
out["lights"] = len(desc.lights)
out["same"] = bool(np.array_equal(result.image, alone.image))
""",
        tmp_path,
    )
    assert out["point_same"] and not out["point_warnings"], out
    assert out["lights"] == 1 and out["same"], out
    for name in ("FlatSUN", "FlatAREA"):
        assert any(f"light {name!r} skipped" in w and "zero along Z" in w for w in out["warnings"]), out


@needs_bpy
def test_a_missing_image_is_drawn_magenta_with_a_warning(tmp_path):
    """An Image Texture whose file is gone: Blender draws it magenta; Celbound drew the plain base colour and
    said nothing."""
    out = run_bpy(
        f"""
scene = new_scene(32, 32)
img = bpy.data.images.new("Gone", 4, 4)
img.filepath_raw = r"{tmp_path}/gone.png"
img.save()
import os; os.remove(r"{tmp_path}/gone.png")
img.source = "FILE"; img.reload()
m = principled_material("Tex", (0.8, 0.8, 0.8))
bsdf = next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
tex = m.node_tree.nodes.new("ShaderNodeTexImage"); tex.image = img
m.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
bpy.ops.mesh.primitive_plane_add(size=4.0); bpy.context.object.data.materials.append(m)
sun = bpy.data.lights.new("Sun", "SUN"); sun.energy = 3.0
scene.collection.objects.link(bpy.data.objects.new("Sun", sun))
add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0), ortho_scale=2.0)
scene.celbound.outline = False
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
out["centre"] = result.image[16, 16, :3].tolist()
""",
        tmp_path,
    )
    red, green, blue = out["centre"]
    assert red > 0.2 and blue > 0.2 and green < 1e-6 and abs(red - blue) < 1e-6, out
    assert any("'Gone'" in w and "magenta" in w for w in out["warnings"]), out


@needs_bpy
def test_a_solidify_outline_shell_draws_a_line_around_its_object(tmp_path):
    """The inverted-hull outline made by hand: a Solidify modifier (flipped normals, no rim, material offset
    1) with a black material whose Backface Culling is on. EEVEE draws a thin line around the sphere; Celbound
    drew a black disc (the shell's near side hid the sphere and shadowed it). Now the sphere's pixels render
    as without the modifier, bit for bit, and the shell's show only as a black ring around them."""
    out = run_bpy(
        """
scene = new_scene(160, 120)
bpy.ops.mesh.primitive_plane_add(size=20.0)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.9, location=(0.0, 0.0, 1.0)); bpy.ops.object.shade_smooth()
sphere = bpy.context.object
sphere.data.materials.append(principled_material("Blue", (0.3, 0.5, 0.9)))
ink = principled_material("Ink", (0.0, 0.0, 0.0)); ink.use_backface_culling = True
sphere.data.materials.append(ink)
sun = bpy.data.lights.new("Sun", "SUN"); sun.energy = 3.0
so = bpy.data.objects.new("Sun", sun); so.rotation_euler = (0.87, 0.0, 0.52); scene.collection.objects.link(so)
add_camera(scene, (0.0, -8.0, 3.0), (0.0, 0.0, 1.0))
scene.celbound.outline = False; scene.celbound.bounces = 0
plain, _ = core_render(scene)
shell = sphere.modifiers.new("Outline", "SOLIDIFY")
shell.thickness = 0.05; shell.offset = 1.0; shell.use_flip_normals = True; shell.material_offset = 1; shell.use_rim = False
hulled, desc = core_render(scene)
out["culling"] = [m.backface_culling for m in desc.materials if m.name == "Ink"]
objects = plain.passes["object"]
sphere_px = objects == objects[60, 80]
out["sphere"] = int(sphere_px.sum())
out["same"] = bool(np.array_equal(hulled.image[sphere_px], plain.image[sphere_px]))
ring = ~sphere_px & (hulled.image[..., :3].max(axis=-1) == 0.0) & (hulled.passes["object"] >= 0)
out["ring"] = int(ring.sum())
""",
        tmp_path,
    )
    assert out["culling"] == [True], out
    assert out["sphere"] > 1000 and out["same"], out
    assert 80 < out["ring"] < 1000, out


@needs_bpy
def test_an_environment_texture_lights_as_its_mean_colour(tmp_path):
    """A world lit by an HDRI (an Environment Texture into the Background's Color) used the Color socket's
    hidden value as its ambient light, whatever the image. Now the image's mean over the sphere (rows weighted
    by their solid angle) is the ambient light and the flat background, and the report says so."""
    out = run_bpy(
        """
scene = new_scene(32, 32)
img = bpy.data.images.new("Sky", 16, 8, float_buffer=True)
px = np.zeros((8, 16, 4), np.float32); px[..., 3] = 1.0
px[4:, :, :3] = (2.0, 1.5, 1.0)  # Blender's rows bottom first: the upper half (sky) bright, the ground dark
img.pixels.foreach_set(px.ravel())
world = scene.world; world.use_nodes = True
tree = world.node_tree
env = tree.nodes.new("ShaderNodeTexEnvironment"); env.image = img
background = next(n for n in tree.nodes if n.type == "BACKGROUND")
tree.links.new(env.outputs["Color"], background.inputs["Color"]); background.inputs["Strength"].default_value = 0.5
add_camera(scene)
desc, _, _, _ = export(scene)
out["world"] = [list(desc.world.color), desc.world.strength, desc.world.warning]
""",
        tmp_path,
    )
    colour, strength, warning = out["world"]
    # Half the sphere (the upper hemisphere) at (2, 1.5, 1), the other half black: the mean is half of it.
    assert max(abs(a - b) for a, b in zip(colour, (1.0, 0.75, 0.5))) < 1e-3 and strength == 0.5, out
    assert "Environment Texture" in warning and "mean colour" in warning, out
    assert "colour space" not in warning, out  # a float image: scene linear, nothing to say


@needs_bpy
def test_an_environment_texture_in_a_tone_mapping_space_is_named(tmp_path):
    """A byte sky image in a tone-mapping space (AgX Base sRGB) is read by its display's encoding, and the
    world's report line names the space, as a material's does (it said nothing)."""
    out = run_bpy(
        """
scene = new_scene(16, 16)
img = bpy.data.images.new("Sky", 8, 4)
img.colorspace_settings.name = "AgX Base sRGB"
world = scene.world; world.use_nodes = True
tree = world.node_tree
env = tree.nodes.new("ShaderNodeTexEnvironment"); env.image = img
tree.links.new(env.outputs["Color"], next(n for n in tree.nodes if n.type == "BACKGROUND").inputs["Color"])
add_camera(scene)
desc, _, _, _ = export(scene)
out["warning"] = desc.world.warning
""",
        tmp_path,
    )
    assert "image 'Sky'" in out["warning"] and "'AgX Base sRGB'" in out["warning"], out


@needs_bpy
def test_each_material_of_a_mesh_reads_its_own_colour_attribute(tmp_path):
    """Three faces of one mesh, three materials: the first multiplies its white by the colour attribute
    'first' (red), the second is plain blue and reads none, the third names an attribute the mesh lacks. As
    in Cycles, the first face is red, the second keeps its blue (one material's attribute used to colour
    every face of the mesh: blue × red), the third is black (a missing attribute reads 0), with a warning."""
    out = run_bpy(
        """
scene = new_scene(96, 32)
verts = [(x, y, 0.0) for x in (-3.0, -1.0, 1.0, 3.0) for y in (-1.0, 1.0)]
faces = [(0, 2, 3, 1), (2, 4, 5, 3), (4, 6, 7, 5)]
me = bpy.data.meshes.new("Strip"); me.from_pydata(verts, [], faces)
for f, slot in zip(me.polygons, (0, 1, 2)):
    f.material_index = slot
red = me.color_attributes.new("first", "FLOAT_COLOR", "CORNER")
red.data.foreach_set("color", np.tile([1.0, 0.0, 0.0, 1.0], len(red.data)).astype(np.float32))
def reading(name, layer, color=(1.0, 1.0, 1.0)):
    mat = principled_material(name, color)
    if layer is not None:
        nodes = mat.node_tree.nodes
        attr = nodes.new("ShaderNodeVertexColor"); attr.layer_name = layer
        bsdf = next(nd for nd in nodes if nd.type == "BSDF_PRINCIPLED")
        mat.node_tree.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
    return mat
for mat in (reading("ReadsFirst", "first"), reading("Blue", None, (0.1, 0.2, 0.9)), reading("ReadsMissing", "nope")):
    me.materials.append(mat)
ob = bpy.data.objects.new("Strip", me); scene.collection.objects.link(ob)
sun = bpy.data.lights.new("Sun", "SUN"); sun.energy = 3.0; sun.angle = 0.0
scene.collection.objects.link(bpy.data.objects.new("Sun", sun))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=6.0)
scene.celbound.bands = 2; scene.celbound.bounces = 0; scene.celbound.outline = False
result, desc = core_render(scene)
img = result.image[..., :3]
out["thirds"] = [img[8:24, c - 8:c + 8].reshape(-1, 3).mean(axis=0).tolist() for c in (16, 48, 80)]
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    first, blue, missing = (np.asarray(c) for c in out["thirds"])
    assert first[0] > 0.5 and first[1] < 0.02 and first[2] < 0.02, out
    assert np.allclose(blue / blue.sum(), np.array([0.1, 0.2, 0.9]) / 1.2, atol=0.01), out
    assert missing.max() < 0.01, out
    assert any("'Strip'" in w and "'nope'" in w and "black" in w for w in out["warnings"]), out


# Cycles 4.5.3 (16 samples, a white diffuse plane 1 m under the light; the centre's 5x5 mean) measured with
# Normalize off and on: ratio of the two. Celbound's power with Normalize off is the normalized one times it.
UNNORMALIZED_CYCLES = {
    "area 2 m square": 17.47819 / 4.36955,  # 4.000: the area
    "area 0.5 x 0.5 m, object scale 2 x 1": 4.15132 / 8.30264,  # 0.5: the scaled area
    "disk 0.5 m": 1.83847 / 9.36324,  # 0.19635 = pi/4 * 0.5^2
    "point radius 0.5 m": 6.27802 / 1.99835,  # 3.1416 = 4 pi r^2
    "point radius 0": 9.97701 / 2.49425,  # 4.000
    "spot radius 0.5 m": 4.2789 / 1.36202,  # 3.1416
    "sun angle 0.5 rad": 0.06122 / 0.31839,  # 0.1923 = pi sin^2(angle / 2)
}


@needs_bpy
def test_light_temperature_and_unnormalized_power_follow_cycles(tmp_path):
    """4.5's light Temperature multiplies the light's colour by its blackbody colour (Cycles: 3000 K on a
    white sun gave (0.5637, 0.2687, 0.0866) = 0.3183 × temperature_color, and × the colour on a red one); 4.x's
    Normalize off multiplies the power by the light's size (the ratios above, measured in Cycles). Both used
    to be ignored."""
    out = run_bpy(
        """
scene = new_scene(16, 16)
add_camera(scene)
bpy.ops.mesh.primitive_plane_add(size=4.0)
def exported(kind, **values):
    light = bpy.data.lights.new("L", kind)
    ob = bpy.data.objects.new("L", light); scene.collection.objects.link(ob)
    scale = values.pop("scale", (1.0, 1.0, 1.0)); ob.scale = scale
    for k, v in values.items():
        setattr(light, k, v)
    _, desc = core_render(scene)
    bpy.data.objects.remove(ob)
    return desc.lights[0], light
cases = {
    "area 2 m square": ("AREA", dict(size=2.0)),
    "area 0.5 x 0.5 m, object scale 2 x 1": ("AREA", dict(size=0.5, scale=(2.0, 1.0, 1.0))),
    "disk 0.5 m": ("AREA", dict(shape="DISK", size=0.5)),
    "point radius 0.5 m": ("POINT", dict(shadow_soft_size=0.5)),
    "point radius 0": ("POINT", dict(shadow_soft_size=0.0)),
    "spot radius 0.5 m": ("SPOT", dict(shadow_soft_size=0.5)),
    "sun angle 0.5 rad": ("SUN", dict(angle=0.5)),
}
out["ratios"] = {}
for name, (kind, values) in cases.items():
    on, _ = exported(kind, energy=100.0, **dict(values))
    off, _ = exported(kind, energy=100.0, normalize=False, **dict(values))
    out["ratios"][name] = off.energy / on.energy
warm, light = exported("SUN", energy=1.0, use_temperature=True, temperature=3000.0, color=(1.0, 0.2, 0.2))
out["warm"] = list(warm.color)
out["expected_warm"] = [c * t for c, t in zip((1.0, 0.2, 0.2), light.temperature_color)]
""",
        tmp_path,
    )
    for name, cycles in UNNORMALIZED_CYCLES.items():
        assert abs(out["ratios"][name] / cycles - 1.0) < 0.005, (name, out["ratios"][name], cycles)
    assert np.allclose(out["warm"], out["expected_warm"], rtol=1e-6), out
    # Cycles' 3000 K white sun: (0.56367, 0.26874, 0.08665) / 0.31831 per channel.
    assert np.allclose(
        np.asarray(out["expected_warm"]) / (1.0, 0.2, 0.2), (1.7708, 0.8443, 0.2722), atol=2e-3
    ), out


@needs_bpy
def test_spread_and_light_linking_are_reported(tmp_path):
    """An area light's Spread and 4.x light and shadow linking are not followed: the render says so, naming
    the light, instead of lighting (and shadowing) every object in silence."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene)
bpy.ops.mesh.primitive_plane_add(size=8.0)
bpy.ops.mesh.primitive_cube_add(location=(0.0, 0.0, 1.0))
receivers = bpy.data.collections.new("Receivers"); receivers.objects.link(bpy.context.object)
area = bpy.data.lights.new("Panel", "AREA"); area.spread = math.radians(15.0)
ob = bpy.data.objects.new("Panel", area); ob.location = (0.0, 0.0, 4.0); scene.collection.objects.link(ob)
lamp = bpy.data.lights.new("Lamp", "POINT")
lob = bpy.data.objects.new("Lamp", lamp); lob.location = (2.0, 0.0, 3.0); scene.collection.objects.link(lob)
lob.light_linking.receiver_collection = receivers
lob.light_linking.blocker_collection = receivers
_, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    warnings = " | ".join(out["warnings"])
    assert "light 'Panel'" in warnings and "Spread 15°" in warnings, out
    assert "light 'Lamp'" in warnings and "light linking" in warnings and "shadow linking" in warnings, out


@needs_bpy
def test_view_layer_material_override_and_indirect_only_collections(tmp_path):
    """The view layer's Material Override replaces every slot of every object (as Cycles renders it); an
    object in an Indirect Only collection is hidden from the camera and keeps its shadow (Cycles), as
    Visible To › Camera off does. Both used to render as if unset."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, -8.0, 5.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_plane_add(size=8.0)
bpy.context.object.data.materials.append(principled_material("Grey", (0.5, 0.5, 0.5)))
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.8, location=(-1.5, 0.0, 1.0))
bpy.context.object.data.materials.append(principled_material("Red", (0.8, 0.1, 0.1)))
bpy.ops.mesh.primitive_cube_add(size=1.2, location=(1.5, 0.0, 1.5)); cube = bpy.context.object
hidden = bpy.data.collections.new("Hidden"); scene.collection.children.link(hidden)
scene.collection.objects.unlink(cube); hidden.objects.link(cube)
bpy.ops.object.light_add(type="SUN", rotation=(0.3, 0.2, 0.0)); bpy.context.object.data.energy = 4.0
scene.celbound.bounces = 0
layer = scene.view_layers[0]
seen, _ = core_render(scene)
layer.layer_collection.children["Hidden"].indirect_only = True
indirect, desc = core_render(scene)
out["camera_visible"] = {i.name: i.camera_visible for i in desc.instances}
objects = lambda r: len(set(r.passes["object"].ravel().tolist()) - {-1})
out["objects"] = [objects(seen), objects(indirect)]
out["shadowed"] = [int((r.passes["band"] == 0).sum()) for r in (seen, indirect)]
layer.material_override = principled_material("Override", (0.9, 0.9, 0.1))
overridden, desc = core_render(scene)
out["materials"] = sorted({desc.materials[m].name for i in desc.instances for m in i.materials})
img = overridden.image[..., :3][overridden.passes["object"] >= 0]
img = img[img.sum(axis=-1) > 0.05]  # not the lines
out["hue"] = (img / np.maximum(img.sum(axis=-1, keepdims=True), 1e-6)).mean(axis=0).tolist()
""",
        tmp_path,
    )
    assert out["camera_visible"] == {"Cube": False, "Plane": True, "Sphere": True}, out
    assert out["objects"] == [3, 2], out
    assert abs(out["shadowed"][1] - out["shadowed"][0]) < 0.2 * out["shadowed"][0], (
        out
    )  # the cube's shadow stays
    assert out["materials"] == ["Override"], out
    assert np.allclose(out["hue"], np.array([0.9, 0.9, 0.1]) / 1.9, atol=0.02), out


@needs_bpy
def test_a_transparent_bsdf_mixed_in_lets_its_share_through(tmp_path):
    """Mix Shader (Principled, Transparent BSDF, factor 0.7) with Render Method Blended on a card: 70% of the
    light passes, as EEVEE and Cycles draw it, over a yellow wall (it used to render opaque); a Transparent
    BSDF alone is invisible."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, -8.0, 1.0), target=(0.0, 0.0, 1.0), lens=40)
bpy.ops.mesh.primitive_plane_add(size=10.0, location=(0.0, 3.0, 1.0), rotation=(1.5707963, 0.0, 0.0))
bpy.context.object.data.materials.append(principled_material("Wall", (0.9, 0.8, 0.1)))
def glass(name, fac, with_bsdf=True):
    mat = principled_material(name, (0.8, 0.1, 0.1))
    if hasattr(mat, "surface_render_method"):
        mat.surface_render_method = "BLENDED"
    else:
        mat.blend_method = "BLEND"
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    out_node = next(nd for nd in nodes if nd.type == "OUTPUT_MATERIAL")
    bsdf = next(nd for nd in nodes if nd.type == "BSDF_PRINCIPLED")
    clear = nodes.new("ShaderNodeBsdfTransparent")
    if not with_bsdf:
        links.new(clear.outputs[0], out_node.inputs["Surface"])
        return mat
    mix = nodes.new("ShaderNodeMixShader"); mix.inputs[0].default_value = fac
    links.new(bsdf.outputs[0], mix.inputs[1]); links.new(clear.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], out_node.inputs["Surface"])
    return mat
card = lambda x: bpy.ops.mesh.primitive_plane_add(size=1.6, location=(x, 0.0, 1.0), rotation=(1.5707963, 0.0, 0.0))
card(-1.2); bpy.context.object.data.materials.append(glass("Glass", 0.7))
card(1.2); bpy.context.object.data.materials.append(glass("Clear", 1.0, with_bsdf=False))
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.0, 0.3)); bpy.context.object.data.energy = 3.0
scene.celbound.bounces = 0; scene.celbound.outline = False
result, desc = core_render(scene)
out["alpha"] = {m.name: [m.alpha, m.alpha_mode] for m in desc.materials}
mix = next(nd for nd in bpy.data.materials["Glass"].node_tree.nodes if nd.type == "MIX_SHADER")
mix.inputs[0].default_value = 0.0
opaque, _ = core_render(scene)
for ob in [o for o in scene.objects if o.name.startswith("Plane.")]:
    bpy.data.objects.remove(ob)
wall, _ = core_render(scene)
px = lambda r, col: r.image[24, col, :3].tolist()
out["glass"], out["opaque"], out["wall_left"] = px(result, 20), px(opaque, 20), px(wall, 20)
out["clear"], out["wall_right"] = px(result, 44), px(wall, 44)
""",
        tmp_path,
    )
    glass, mode = out["alpha"]["Glass"]
    assert abs(glass - 0.3) < 1e-6 and mode == "blend", out
    assert out["alpha"]["Clear"][0] == 0.0, out
    # 0.3 of the red card over 0.7 of the yellow wall behind it.
    expected = 0.3 * np.asarray(out["opaque"]) + 0.7 * np.asarray(out["wall_left"])
    assert np.allclose(out["glass"], expected, atol=0.02), out
    assert np.allclose(out["clear"], out["wall_right"], atol=1e-3), out


@needs_bpy
def test_glow_through_a_transparent_mix_and_the_colours_of_other_bsdfs(tmp_path):
    """A ghost: Mix Shader (Transparent BSDF, Emission (1, 0.6, 0.1), factor 0.5) on a sphere over a black
    world draws its glow alone, half see-through, adding at both faces as in Cycles (0.75 × the colour at
    the centre: 0.5 in front, 0.5 × 0.5 behind); it used to draw grey lit bands under the glow. Glass,
    Glossy and Refraction BSDFs band their own colour (they used to take the grey viewport colour)."""
    out = run_bpy(
        """
scene = new_scene(48, 48)
add_camera(scene, location=(0.0, -6.0, 0.0), target=(0.0, 0.0, 0.0), lens=50)
def only(name, kind, color):
    mat = bpy.data.materials.new(name); mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for nd in list(nodes):
        if nd.type != "OUTPUT_MATERIAL": nodes.remove(nd)
    shader = nodes.new(kind); shader.inputs["Color"].default_value = (*color, 1.0)
    links.new(shader.outputs[0], next(nd for nd in nodes if nd.type == "OUTPUT_MATERIAL").inputs["Surface"])
    return mat, shader
ghost, emission = only("Ghost", "ShaderNodeEmission", (1.0, 0.6, 0.1))
nodes, links = ghost.node_tree.nodes, ghost.node_tree.links
mix = nodes.new("ShaderNodeMixShader"); mix.inputs[0].default_value = 0.5
clear = nodes.new("ShaderNodeBsdfTransparent")
links.new(clear.outputs[0], mix.inputs[1]); links.new(emission.outputs[0], mix.inputs[2])
links.new(mix.outputs[0], next(nd for nd in nodes if nd.type == "OUTPUT_MATERIAL").inputs["Surface"])
if hasattr(ghost, "surface_render_method"):
    ghost.surface_render_method = "BLENDED"
else:
    ghost.blend_method = "BLEND"
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, segments=48, ring_count=24)
bpy.context.object.data.materials.append(ghost)
bpy.ops.object.shade_smooth()
for x, (name, kind, color) in zip((-3.0, 3.0, 6.0), [("Glass", "ShaderNodeBsdfGlass", (0.1, 0.2, 0.9)),
        ("Glossy", "ShaderNodeBsdfGlossy", (0.9, 0.1, 0.1)), ("Refraction", "ShaderNodeBsdfRefraction", (0.1, 0.9, 0.1))]):
    bpy.ops.mesh.primitive_cube_add(location=(x, 4.0, 0.0))
    bpy.context.object.data.materials.append(only(name, kind, color)[0])
bpy.ops.object.light_add(type="SUN", rotation=(0.5, 0.3, 0.0))
scene.celbound.outline = False; scene.celbound.bounces = 0
result, desc = core_render(scene)
out["materials"] = {m.name: dict(base=list(m.base_color), alpha=m.alpha, emission=list(m.emission_color)) for m in desc.materials}
out["centre"] = result.image[24, 24, :3].tolist()
""",
        tmp_path,
    )
    ghost = out["materials"]["Ghost"]
    assert ghost["base"] == [0.0, 0.0, 0.0] and abs(ghost["alpha"] - 0.5) < 1e-6, out
    assert np.allclose(out["centre"], 0.75 * np.array([1.0, 0.6, 0.1]), atol=0.01), out
    for name, color in (
        ("Glass", (0.1, 0.2, 0.9)),
        ("Glossy", (0.9, 0.1, 0.1)),
        ("Refraction", (0.1, 0.9, 0.1)),
    ):
        assert np.allclose(out["materials"][name]["base"], color, atol=1e-6), (name, out)


@needs_bpy
def test_glow_mixed_with_a_transparent_bsdf_by_a_linked_factor_keeps_its_strength(tmp_path):
    """Mix Shader (Transparent BSDF, Emission (1, 0.6, 0.1)) on flat planes over a black world, the factor
    linked to a Value node of 0.3 (folded: alpha 0.3) and unlinked at 0.3: both draw 0.3 × the colour, as
    Cycles does. The linked factor's emission was weighed by 0.5 and divided by the folded 0.7 (0.21 ×)."""
    out = run_bpy(
        """
scene = new_scene(64, 32)
add_camera(scene, location=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0), ortho_scale=2.0)
for x, name in ((-0.5, "Value"), (0.5, "Unlinked")):
    mat = bpy.data.materials.new(name); mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for nd in list(nodes):
        if nd.type != "OUTPUT_MATERIAL": nodes.remove(nd)
    glow = nodes.new("ShaderNodeEmission"); glow.inputs["Color"].default_value = (1.0, 0.6, 0.1, 1.0)
    mix = nodes.new("ShaderNodeMixShader"); clear = nodes.new("ShaderNodeBsdfTransparent")
    links.new(clear.outputs[0], mix.inputs[1]); links.new(glow.outputs[0], mix.inputs[2])
    if name == "Value":
        value = nodes.new("ShaderNodeValue"); value.outputs[0].default_value = 0.3
        links.new(value.outputs[0], mix.inputs[0])
    else:
        mix.inputs[0].default_value = 0.3
    links.new(mix.outputs[0], next(nd for nd in nodes if nd.type == "OUTPUT_MATERIAL").inputs["Surface"])
    if hasattr(mat, "surface_render_method"):
        mat.surface_render_method = "BLENDED"
    else:
        mat.blend_method = "BLEND"
    bpy.ops.mesh.primitive_plane_add(size=0.8, location=(x, 0.0, 0.0))
    bpy.context.object.data.materials.append(mat)
scene.celbound.outline = False; scene.celbound.bounces = 0
result, desc = core_render(scene)
out["value"], out["unlinked"] = result.image[16, 16, :3].tolist(), result.image[16, 48, :3].tolist()
""",
        tmp_path,
    )
    for name in ("value", "unlinked"):
        assert np.allclose(out[name], 0.3 * np.array([1.0, 0.6, 0.1]), atol=0.005), out


@needs_bpy
def test_point_clouds_and_volumes_are_reported(tmp_path):
    """Geometry Nodes' Mesh to Points and a Volume object: Cycles draws them, Celbound does not, and the
    render's report now says so (as for hair) instead of leaving them out in silence."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene)
bpy.ops.mesh.primitive_cube_add(); cube = bpy.context.object; cube.name = "Dots"
tree = bpy.data.node_groups.new("ToPoints", "GeometryNodeTree")
tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
gin, gout = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
points = tree.nodes.new("GeometryNodeMeshToPoints")
tree.links.new(gin.outputs[0], points.inputs["Mesh"]); tree.links.new(points.outputs["Points"], gout.inputs[0])
cube.modifiers.new("ToPoints", "NODES").node_group = tree
volume = bpy.data.objects.new("Smoke", bpy.data.volumes.new("Smoke")); scene.collection.objects.link(volume)
bpy.ops.object.light_add(type="SUN")
_, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    warnings = " | ".join(out["warnings"])
    assert "point clouds are not drawn ('Dots')" in warnings, out
    assert "volumes are not drawn ('Smoke')" in warnings, out


@needs_bpy
def test_normal_maps_bump_and_displacement_are_reported(tmp_path):
    """Relief from an object-space Normal Map, a Bump node (through a Reroute) or a Displacement output is not rendered: the
    report names each material's sources instead of shading flat in silence; a muted link is no source."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene)
def relief_material(name):
    m = bpy.data.materials.new(name); m.use_nodes = True
    return m, m.node_tree, m.node_tree.nodes["Principled BSDF"]
mapped, tree, bsdf = relief_material("Mapped")
nmap = tree.nodes.new("ShaderNodeNormalMap"); nmap.name = "Detail"; nmap.space = "OBJECT"  # tangent space is followed
tree.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"])
bumped, tree, bsdf = relief_material("Bumped")
bump = tree.nodes.new("ShaderNodeBump"); bump.name = "Grain"
reroute = tree.nodes.new("NodeReroute")
tree.links.new(bump.outputs["Normal"], reroute.inputs[0]); tree.links.new(reroute.outputs[0], bsdf.inputs["Normal"])
disp = tree.nodes.new("ShaderNodeDisplacement"); disp.name = "Height"
tree.links.new(disp.outputs[0], tree.nodes["Material Output"].inputs["Displacement"])
muted, tree, bsdf = relief_material("Muted")
nmap = tree.nodes.new("ShaderNodeNormalMap")
tree.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"]).is_muted = True
for i, m in enumerate((mapped, bumped, muted)):
    bpy.ops.mesh.primitive_cube_add(location=(2.5 * i - 2.5, 0.0, 0.0)); bpy.context.object.data.materials.append(m)
bpy.ops.object.light_add(type="SUN")
_, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    by_material = {w.split("'")[1]: w for w in out["warnings"] if w.startswith("material ")}
    assert "the Normal of 'Principled BSDF' (from 'Detail') is not rendered" in by_material["Mapped"], out
    assert (
        "the Normal of 'Principled BSDF' (from 'Grain') and the output's Displacement (from 'Height') are not rendered"
        in by_material["Bumped"]
    ), out
    assert "Muted" not in by_material, out


@needs_bpy
def test_unlinked_surfaces_non_finite_values_and_shadow_catchers(tmp_path):
    """QA's scenes built by hand: a material whose Material Output has nothing in Surface is black (Cycles); a
    NaN Base Color or world colour renders with 0 there and says so (it failed the whole render); a light
    with a NaN colour is skipped and named (it made a cyan light); a shadow catcher is named. (An infinite
    location is Blender's largest float, a place too far to show anything, as in Cycles.) A Principled BSDF's
    Metallic and Coat are named as not rendered, and so is a mix of diffuse BSDFs by a factor that is not
    followed (a Layer Weight)."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene)
empty = bpy.data.materials.new("Empty"); empty.use_nodes = True
tree = empty.node_tree
tree.links.remove(tree.nodes["Material Output"].inputs["Surface"].links[0])
broken = bpy.data.materials.new("Broken"); broken.use_nodes = True
broken.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (float("nan"), 0.5, 0.25, 1.0)
metal = bpy.data.materials.new("Metal"); metal.use_nodes = True
metal.node_tree.nodes["Principled BSDF"].inputs["Metallic"].default_value = 1.0
metal.node_tree.nodes["Principled BSDF"].inputs["Coat Weight"].default_value = 0.5
fresnel = bpy.data.materials.new("Fresnel"); fresnel.use_nodes = True; nt = fresnel.node_tree
mix = nt.nodes.new("ShaderNodeMixShader"); diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
nt.links.new(nt.nodes.new("ShaderNodeLayerWeight").outputs["Facing"], mix.inputs[0])
nt.links.new(nt.nodes["Principled BSDF"].outputs[0], mix.inputs[1]); nt.links.new(diffuse.outputs[0], mix.inputs[2])
nt.links.new(mix.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
for i, m in enumerate((empty, broken, metal, fresnel)):
    bpy.ops.mesh.primitive_cube_add(location=(2.5 * i - 1.25, 0.0, 0.0)); bpy.context.object.data.materials.append(m)
bpy.ops.mesh.primitive_plane_add(size=8.0, location=(0.0, 0.0, -1.0)); bpy.context.object.name = "Catcher"
bpy.context.object.is_shadow_catcher = True
cyan = bpy.data.lights.new("Cyan", "POINT"); cyan.color = (float("nan"), 1.0, 1.0)
ob = bpy.data.objects.new("Cyan", cyan); ob.location = (0.0, 0.0, 3.0); scene.collection.objects.link(ob)
bpy.ops.object.light_add(type="SUN")
set_world_color(scene, (float("nan"), 0.1, 0.1))
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
out["materials"] = {m.name: list(m.base_color) for m in desc.materials}
out["lights"] = len(desc.lights)
out["world"] = list(desc.world.color)
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    warnings = " | ".join(out["warnings"])
    assert (
        out["materials"]["Empty"] == [0.0, 0.0, 0.0]
        and "nothing is linked to its Material Output" in warnings
    )
    assert out["materials"]["Broken"] == [0.0, 0.5, 0.25] and "its base color" in warnings, out
    assert out["world"][0] == 0.0 and "world" in warnings and "not finite" in warnings, out
    assert out["lights"] == 1, out
    assert "light 'Cyan' skipped" in warnings, warnings
    assert "shadow catchers are drawn as ordinary objects ('Catcher')" in warnings, warnings
    assert "material 'Metal': its Metallic 1, Coat 0.5 are not rendered (diffuse toon shading)" in warnings, (
        warnings
    )
    assert sum("not rendered (diffuse" in w for w in out["warnings"]) == 1, warnings
    assert "material 'Fresnel': its diffuse BSDFs' mix is not followed (Layer Weight)" in warnings, warnings


@needs_bpy
def test_a_light_whose_diffuse_ray_visibility_is_off_lights_nothing(tmp_path):
    """Object › Visibility › Ray Visibility › Diffuse off on a light: Cycles' diffuse surfaces get none of its
    light, nor do Celbound's bands (the light is left out, and the report says its glossy light is lost)."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, 0.0, 6.0), target=(0.0, 0.0, 0.0), lens=30)
scene.celbound.bounces = 0; scene.celbound.outline = False
bpy.ops.mesh.primitive_plane_add(size=8.0)
def point(name, x):
    ob = bpy.data.objects.new(name, bpy.data.lights.new(name, "POINT"))
    ob.data.energy = 500.0; ob.location = (x, 0.0, 2.0); scene.collection.objects.link(ob)
    return ob
point("Right", 2.0)
result, desc = core_render(scene)
out["one_image"] = float(result.image[..., :3].mean())
hidden = point("Hidden", -2.0)
hidden.visible_diffuse = False
result, desc = core_render(scene)
out["hidden_image"] = float(result.image[..., :3].mean())
out["lights"] = len(desc.lights)
out["warnings"] = desc.warnings
""",
        tmp_path,
    )
    assert out["lights"] == 1, out
    assert out["hidden_image"] == out["one_image"], out
    assert any("'Hidden'" in w and "Diffuse ray visibility is off" in w for w in out["warnings"]), out


@needs_bpy
def test_motion_blur_and_depth_of_field_are_reported_as_not_rendered(tmp_path):
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene, location=(0.0, -6.0, 2.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_cube_add()
_, plain = core_render(scene)
scene.render.use_motion_blur = True
scene.camera.data.dof.use_dof = True
_, asked = core_render(scene)
out["plain"] = plain.warnings
out["asked"] = asked.warnings
""",
        tmp_path,
    )
    assert not any("motion blur" in w or "depth of field" in w for w in out["plain"]), out
    assert any("motion blur is not rendered" in w for w in out["asked"]), out
    assert any("depth of field is not rendered" in w for w in out["asked"]), out


@needs_bpy
def test_geometry_nodes_instances_on_a_curve_are_drawn_beside_its_own_mesh(tmp_path):
    """A bevelled curve whose geometry nodes put cubes on a grid's points (one of them at the curve's own
    origin): Blender yields the curve, its own mesh and each cube as instances of the curve; Celbound draws
    the curve's mesh once and every cube."""
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene, location=(0, -12, 6), target=(0, 0, 0), lens=30)
bpy.ops.curve.primitive_bezier_circle_add(radius=3)
curve = bpy.context.object
curve.data.bevel_depth = 0.1
curve.data.name = "Rail"  # the curve's data named apart from its object
tree = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
curve.modifiers.new("GN", "NODES").node_group = tree
tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
n = tree.nodes
gi = n.new("NodeGroupInput"); go = n.new("NodeGroupOutput")
grid = n.new("GeometryNodeMeshGrid")
grid.inputs["Vertices X"].default_value = 3; grid.inputs["Vertices Y"].default_value = 3
grid.inputs["Size X"].default_value = 4; grid.inputs["Size Y"].default_value = 4
cube = n.new("GeometryNodeMeshCube"); cube.inputs["Size"].default_value = (0.5, 0.5, 0.5)
points = n.new("GeometryNodeInstanceOnPoints"); join = n.new("GeometryNodeJoinGeometry")
tree.links.new(grid.outputs["Mesh"], points.inputs["Points"])
tree.links.new(cube.outputs["Mesh"], points.inputs["Instance"])
tree.links.new(gi.outputs[0], join.inputs[0]); tree.links.new(points.outputs["Instances"], join.inputs[0])
tree.links.new(join.outputs[0], go.inputs[0])
dg = bpy.context.evaluated_depsgraph_get()
ob = curve.evaluated_get(dg)
mesh = ob.to_mesh(); mesh.calc_loop_triangles(); out["curve"] = len(mesh.loop_triangles); ob.to_mesh_clear()
result, desc = core_render(scene)
out["celbound"] = int(result.stats["triangles_instanced"])
out["instances"] = len(desc.instances)
""",
        tmp_path,
    )
    assert out["instances"] == 1 + 9, out
    assert out["celbound"] == out["curve"] + 9 * 12, out


@needs_bpy
def test_a_shader_inside_a_node_group_is_reported_as_not_followed(tmp_path):
    """A material whose Surface comes from a Group node wrapping a BSDF (a shader library): Celbound does
    not follow shaders into groups; it uses the viewport colour and the report says so."""
    out = run_bpy(
        """
scene = new_scene(32, 24)
add_camera(scene, location=(0.0, -6.0, 2.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_uv_sphere_add()
mat = bpy.data.materials.new("Skin"); mat.use_nodes = True
bpy.context.object.data.materials.append(mat)
group = bpy.data.node_groups.new("ToonSkin", "ShaderNodeTree")
group.interface.new_socket("Shader", in_out="OUTPUT", socket_type="NodeSocketShader")
inner = group.nodes.new("ShaderNodeBsdfDiffuse"); output = group.nodes.new("NodeGroupOutput")
group.links.new(inner.outputs[0], output.inputs[0])
nodes = mat.node_tree.nodes
for nd in list(nodes):
    if nd.type != "OUTPUT_MATERIAL":
        nodes.remove(nd)
node = nodes.new("ShaderNodeGroup"); node.node_tree = group
mat.node_tree.links.new(node.outputs[0], nodes["Material Output"].inputs["Surface"])
_, desc = core_render(scene)
out["warnings"] = desc.warnings
""",
        tmp_path,
    )
    assert any("node group" in w and "not followed" in w for w in out["warnings"]), out
