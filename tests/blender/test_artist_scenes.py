"""Scenes built the way an artist builds them, which once rendered wrongly (bpy wheel, Blender 4.5): objects
scaled to zero (flat, or hidden so), scaled cameras, faces whose material slot is past the last one, and
text, curve and metaball objects (whose geometry the depsgraph yields twice). Each compares what Celbound
draws with what Blender draws (Workbench's object silhouettes) or with the geometry Blender counts."""

from __future__ import annotations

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
"""


@needs_bpy
def test_objects_scaled_to_zero_render_as_blender_draws_them(tmp_path):
    """A cube scaled (1, 0, 1) is a flat square in Blender, one scaled 0 is hidden; both used to fail the
    whole render (the core cannot invert their transforms). Moving an object to zero scale in a kept scene
    (an animation keyed to 0) rebuilds it the same way."""
    out = run_bpy(
        SILHOUETTES
        + """
scene = new_scene(120, 80)
add_camera(scene, location=(0.0, -9.0, 0.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_cube_add(location=(-2.0, 0.0, 0.0)); flat = bpy.context.object; flat.scale = (1.0, 0.0, 1.0)
bpy.ops.mesh.primitive_cube_add(location=(2.0, 0.0, 0.0)); gone = bpy.context.object; gone.scale = (0.0, 0.0, 0.0)
bpy.ops.mesh.primitive_uv_sphere_add(location=(2.0, 0.0, 0.0), radius=0.8)
bpy.ops.object.light_add(type="SUN")
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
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
    assert out["covered"] > 500, out
    assert out["iou"] > 0.97, out
    assert out["sames"] == [True, True, True], out


@needs_bpy
def test_a_scaled_camera_frames_the_scene_as_blender_does(tmp_path):
    """Blender ignores a camera's scale (orthographic or perspective, uniform or not)."""
    out = run_bpy(
        SILHOUETTES
        + """
scene = new_scene(120, 80)
cam = add_camera(scene, location=(0.0, -9.0, 2.0), target=(0.0, 0.0, 0.0), lens=35)
bpy.ops.mesh.primitive_cube_add(location=(-2.0, 0.0, 0.0))
bpy.ops.mesh.primitive_uv_sphere_add(location=(1.5, 0.0, 0.5), radius=0.8)
bpy.ops.object.light_add(type="SUN")
ious = {}
for kind, scale in (("persp", (1.0, 2.0, 1.0)), ("ortho", (2.0, 2.0, 2.0))):
    if kind == "ortho":
        cam.data.type = "ORTHO"; cam.data.ortho_scale = 7.0
    cam.scale = scale
    result, desc = core_render(scene)
    ious[kind] = mask_iou(result.passes["object"] >= 0, workbench_alpha(scene))
out["ious"] = ious
""",
        tmp_path,
    )
    assert all(v > 0.97 for v in out["ious"].values()), out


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
    geometry: Celbound draws it once (a half-transparent text was composited over itself)."""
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
""",
        tmp_path,
    )
    assert out["celbound"] == out["blender"] > 0, out
    assert len(out["instances"]) == 3, out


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
    """A Mix Shader's factor picks the BSDF whose colour the toon shading takes (Fac 0: Shader 1, as Blender
    shows it); the UV map marked for rendering is the one used, not the one active for editing; a world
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
    for fac, want in ((0.0, green), (0.3, green), (0.7, red), (1.0, red)):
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
    core refuses it); it is left out, named in the report, and the image is the scene's without it."""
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
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
out["lights"] = len(desc.lights)
out["same"] = bool(np.array_equal(result.image, alone.image))
""",
        tmp_path,
    )
    assert out["lights"] == 1 and out["same"], out
    assert any("'Dark' skipped" in w and "negative" in w for w in out["warnings"]), out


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
