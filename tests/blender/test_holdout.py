"""Holdouts (docs/guide.md, "Holdouts"): a sphere marked holdout (``Object.is_holdout``) and a cube in a
holdout collection (the view layer's ``LayerCollection.holdout``) in front of a lit plane. Their pixels are
alpha 0 and the rest opaque; the alpha < 0.5 mask matches Cycles' by IoU >= 0.97 (bpy wheel, Blender 4.5), and
in Debian's ``blender -b`` (3.4, through the engine and an EXR) the holes are where the objects are."""

from __future__ import annotations


import numpy as np

from .conftest import mask_iou, needs_blender, needs_bpy, render_in_blender, run_bpy

# The sun, the camera and the world of both scenes.
LIGHT_AND_CAMERA = """
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0; light.angle = 0.0
lo = bpy.data.objects.new("Sun", light); scene.collection.objects.link(lo); lo.rotation_euler = (0.5, 0.3, 0.0)
cam = bpy.data.cameras.new("C")
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, -8.0, 4.0); co.rotation_euler = (1.15, 0.0, 0.0)
set_world_color(scene, (0.1, 0.1, 0.1))
"""

SCENE = f"""
scene.render.resolution_x, scene.render.resolution_y = 96, 64
bpy.ops.mesh.primitive_plane_add(size=12.0)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.9, location=(-1.2, 0.0, 1.0))
bpy.context.object.name = "HeldSphere"
bpy.context.object.is_holdout = True
bpy.ops.mesh.primitive_cube_add(size=1.4, location=(1.4, 0.0, 0.7))
cube = bpy.context.object; cube.name = "HeldCube"
held = bpy.data.collections.new("Held"); scene.collection.children.link(held)
for c in list(cube.users_collection): c.objects.unlink(cube)
held.objects.link(cube)
bpy.context.view_layer.layer_collection.children["Held"].holdout = True
{LIGHT_AND_CAMERA}
scene.render.film_transparent = False
scene.celbound.bands = 2; scene.celbound.bounces = 0
"""


@needs_bpy
def test_holdouts_match_cycles_alpha(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(96, 64)
{SCENE}
result, desc = core_render(scene)
out["held"] = sorted(i.name for i in desc.instances if i.holdout)
alpha = result.image[..., 3]
out["celbound"] = (alpha < 0.5).tolist()
out["opaque_rest"] = bool(np.all(alpha[alpha >= 0.5] == 1.0))
out["hole_rgb"] = float(np.abs(result.image[alpha < 0.5][:, :3]).max())
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 8; c.use_denoising = False; c.max_bounces = 0
render_exr(scene, "cycles.exr")
cy = read_image("cycles.exr")
out["cycles"] = (cy[..., 3] < 0.5).tolist()
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", result.image); write_png(r"{tmp_path}/cycles.png", cy)
""",
        tmp_path,
        timeout=600,
    )
    assert out["held"] == ["HeldCube", "HeldSphere"], out["held"]
    mask, ref = np.array(out["celbound"]), np.array(out["cycles"])
    score = mask_iou(mask, ref)
    print("holdout mask IoU vs Cycles:", score, int(mask.sum()), int(ref.sum()))
    assert mask.sum() > 400 and score >= 0.97, score
    assert out["opaque_rest"] and out["hole_rgb"] == 0.0


@needs_bpy
def test_instances_take_holdout_and_indirect_only_from_their_instancer_only(tmp_path):
    """Scatter sources kept in a Holdout or an Indirect Only collection, or marked Holdout themselves in an
    excluded collection (the usual asset layout), hold out or hide only themselves: their instances (a
    collection-instance empty) render as Cycles draws them (Cycles: the instancer's ``holdout_get``)."""
    out = run_bpy(
        f"""
scene = new_scene(64, 48)
{LIGHT_AND_CAMERA}
bpy.ops.mesh.primitive_plane_add(size=12.0)
sources = bpy.data.collections.new("Sources"); scene.collection.children.link(sources)
bpy.ops.mesh.primitive_cube_add(size=1.5, location=(0.0, 30.0, 0.75))  # the source: out of view
source = bpy.context.object; source.name = "Rock"
for c in list(source.users_collection): c.objects.unlink(source)
sources.objects.link(source)
sources.instance_offset = (0.0, 30.0, 0.0)
for k in range(2):
    e = bpy.data.objects.new(f"Scatter{{k}}", None); scene.collection.objects.link(e)
    e.instance_type = "COLLECTION"; e.instance_collection = sources; e.location = (-1.5 + 3.0 * k, 0.0, 0.0)
layer = bpy.context.view_layer.layer_collection.children["Sources"]
for case in ("holdout", "indirect_only", "own holdout, excluded"):
    layer.holdout = case == "holdout"
    layer.indirect_only = case == "indirect_only"
    layer.exclude = source.is_holdout = case.startswith("own")
    result, desc = core_render(scene)
    out[case] = {{i.name: [i.holdout, i.camera_visible] for i in desc.instances if "Rock" in i.name}}
    out[case + " opaque"] = int((result.image[..., 3] > 0.5).sum())
scene.render.film_transparent = True  # the last case, against Cycles
out["celbound"] = (np.asarray(core_render(scene)[0].image)[..., 3] > 0.5).tolist()
scene.render.engine = "CYCLES"
scene.cycles.samples = 4
scene.cycles.use_denoising = False
render_exr(scene, "cycles.exr")
out["cycles"] = (read_image("cycles.exr")[..., 3] > 0.5).tolist()
""",
        tmp_path,
        timeout=600,
    )
    for case in ("holdout", "indirect_only"):  # the source itself holds out, or hides from the camera
        assert out[case]["Rock"] == ([True, True] if case == "holdout" else [False, False]), out[case]
    for case in ("holdout", "indirect_only", "own holdout, excluded"):
        instances = {name: flags for name, flags in out[case].items() if name != "Rock"}
        assert sorted(instances) == ["Scatter0/Rock", "Scatter1/Rock"], out[case]
        assert all(flags == [False, True] for flags in instances.values()), (case, out[case])
        assert out[case + " opaque"] == 64 * 48, (case, out[case + " opaque"])  # no hole in the plane
    mask, ref = np.array(out["celbound"]), np.array(out["cycles"])
    assert mask_iou(mask, ref) >= 0.97, mask_iou(mask, ref)


@needs_blender
def test_holdouts_in_blender_3_4(tmp_path):
    out = render_in_blender(
        tmp_path, f"""scene.world = bpy.data.worlds.new("W")\n{SCENE}""", 'out["alpha"] = px[..., 3].tolist()'
    )
    alpha = np.array(out["alpha"])
    holes = alpha < 0.5
    # The sphere projects left of the centre, the cube right of it; both are holes, the plane and sky not.
    assert holes[:, :40].sum() > 150 and holes[:, 56:].sum() > 150, holes.sum()
    assert not holes[:6].any() and not holes[-4:].any()


HOLDOUT_SHADERS = f"""
scene.render.resolution_x, scene.render.resolution_y = 96, 64
def holdout_material(name, mixed=False):
    m = bpy.data.materials.new(name); m.use_nodes = True; nt = m.node_tree
    out = next(n for n in nt.nodes if n.type == "OUTPUT_MATERIAL")
    hold = nt.nodes.new("ShaderNodeHoldout")
    if mixed:
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(hold.outputs[0], mix.inputs[1]); nt.links.new(nt.nodes["Principled BSDF"].outputs[0], mix.inputs[2])
        nt.links.new(mix.outputs[0], out.inputs["Surface"])
    else:
        nt.links.new(hold.outputs[0], out.inputs["Surface"])
    return m
bpy.ops.mesh.primitive_plane_add(size=12.0)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.9, location=(-1.2, 0.0, 1.0))
sphere = bpy.context.object; sphere.name = "HoldSphere"
sphere.data.materials.append(holdout_material("Hold")); sphere.data.materials.append(bpy.data.materials["Hold"])
bpy.ops.mesh.primitive_cube_add(size=1.4, location=(1.4, 0.0, 0.7))
cube = bpy.context.object; cube.name = "HalfCube"
cube.data.materials.append(bpy.data.materials["Hold"]); cube.data.materials.append(bpy.data.materials.new("Grey"))
for p in cube.data.polygons: p.material_index = p.index % 2
bpy.ops.mesh.primitive_ico_sphere_add(radius=0.4, location=(0.2, -1.5, 0.4))
bpy.context.object.name = "MixedBall"; bpy.context.object.data.materials.append(holdout_material("HoldMix", True))
{LIGHT_AND_CAMERA}
scene.celbound.bands = 2; scene.celbound.bounces = 0
"""


@needs_bpy
def test_holdout_shader_cuts_a_hole_as_in_cycles(tmp_path):
    """A Holdout shader on every slot of an object holds it out (alpha 0, RGB 0) as in Cycles (its mask's IoU
    with Cycles' >= 0.97; it used to render as an opaque grey object, unreported); a Holdout on some faces,
    and one mixed with a BSDF, are named in the report."""
    out = run_bpy(
        f"""
scene = new_scene(96, 64)
{HOLDOUT_SHADERS}
bpy.data.objects["HalfCube"].hide_render = True; bpy.data.objects["MixedBall"].hide_render = True
result, desc = core_render(scene)
out["held"] = sorted(i.name for i in desc.instances if i.holdout)
out["warnings"] = desc.warnings
alpha = result.image[..., 3]
out["celbound"] = (alpha < 0.5).tolist()
out["hole_rgb"] = float(np.abs(result.image[alpha < 0.5][:, :3]).max()) if (alpha < 0.5).any() else None
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 4; c.use_denoising = False; c.max_bounces = 0
render_exr(scene, "cycles.exr")
out["cycles"] = (read_image("cycles.exr")[..., 3] < 0.5).tolist()
scene.render.engine = "CELBOUND"
bpy.data.objects["HalfCube"].hide_render = False; bpy.data.objects["MixedBall"].hide_render = False
desc = export(scene)[0]
out["held_all"] = sorted(i.name for i in desc.instances if i.holdout)
out["warnings_all"] = desc.warnings
""",
        tmp_path,
        timeout=600,
    )
    print(out["held"], out["warnings_all"])
    assert out["held"] == ["HoldSphere"] and out["held_all"] == ["HoldSphere"], out
    mask, ref = np.array(out["celbound"]), np.array(out["cycles"])
    score = mask_iou(mask, ref)
    assert ref.sum() > 300 and score >= 0.97, score
    assert out["hole_rgb"] == 0.0
    warnings = " | ".join(out["warnings_all"])
    assert "object 'HalfCube': its Holdout material ('Hold') cannot hold out part of an object" in warnings
    assert "material 'HoldMix': its Holdout shader is mixed with other shaders" in warnings


@needs_blender
def test_holdout_shader_in_blender_3_4(tmp_path):
    out = render_in_blender(
        tmp_path,
        f"""scene.world = bpy.data.worlds.new("W")\n{HOLDOUT_SHADERS}""",
        'out["alpha"] = px[..., 3].tolist()',
    )
    alpha = np.array(out["alpha"])
    holes = alpha < 0.5
    # The holdout sphere projects left of the centre; the half-held cube and the mixed ball stay opaque.
    assert holes[:, :40].sum() > 150 and not holes[:, 56:].any(), holes.sum()


@needs_bpy
def test_no_lines_around_a_holdout_on_transparent_film(tmp_path):
    """A holdout cube (the object's Holdout, a holdout collection, a Holdout shader) alone on transparent film
    leaves the whole frame at alpha 0, as in Cycles: it used to be outlined by an opaque line on the film
    around the hole (152 pixels here at the default line settings and width 4)."""
    out = run_bpy(
        """
for how in ("object", "collection", "shader"):
    scene = new_scene(96, 64); scene.render.film_transparent = True
    scene.celbound.outline_width = 4.0
    bpy.ops.mesh.primitive_cube_add(size=1.4, location=(0.0, 0.0, 0.7)); cube = bpy.context.object
    if how == "object":
        cube.is_holdout = True
    elif how == "collection":
        held = bpy.data.collections.new("Held"); scene.collection.children.link(held)
        scene.collection.objects.unlink(cube); held.objects.link(cube)
        bpy.context.view_layer.layer_collection.children["Held"].holdout = True
    else:
        m = bpy.data.materials.new("Hold"); m.use_nodes = True; nt = m.node_tree
        nt.links.new(nt.nodes.new("ShaderNodeHoldout").outputs[0], nt.nodes["Material Output"].inputs["Surface"])
        cube.data.materials.append(m)
    add_camera(scene, location=(3.0, -6.0, 3.0), target=(0.0, 0.0, 0.5))
    light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
    scene.collection.objects.link(bpy.data.objects.new("Sun", light))
    result, desc = core_render(scene)
    out[how] = dict(held=[i.name for i in desc.instances if i.holdout], opaque=int((result.image[..., 3] > 0).sum()))
""",
        tmp_path,
        timeout=600,
    )
    print(out)
    for how in ("object", "collection", "shader"):
        assert out[how]["held"] == ["Cube"] and out[how]["opaque"] == 0, (how, out[how])
