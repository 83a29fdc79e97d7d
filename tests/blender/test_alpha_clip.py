"""Alpha-clipped materials (docs/guide.md, "Transparency"): a leaf-shaped card (a Principled BSDF whose Alpha is
an Image Texture's Alpha output: a disk with a round hole) over a transparent film. The add-on exports it as
"clip" (3.4-4.1: blend_method CLIP; 4.2+: surface_render_method DITHERED with binary alpha), and its alpha mask
matches Cycles' on the same file by IoU >= 0.95 (bpy wheel, Blender 4.5), and in Debian's ``blender -b`` (3.4,
through the engine and an EXR) the hole and the clipped corners are transparent.

Why 0.95: Celbound takes one sample at each pixel centre, Cycles averages 16 over the pixel; along the card's
outline (the disk's rim and the hole's, about 2·π·(29 + 10) ≈ 250 pixels of an area of about 2,400) a pixel can
fall either side of alpha 0.5, so a ring of rim pixels may differ; everywhere else the masks agree."""

from __future__ import annotations

import numpy as np

from .conftest import mask_iou, needs_blender, needs_bpy, render_in_blender, run_bpy

SCENE = """
scene.render.resolution_x, scene.render.resolution_y = 80, 64
n = 64
yy, xx = np.mgrid[0:n, 0:n]
r = np.hypot(xx + 0.5 - n / 2, yy + 0.5 - n / 2)
alpha = ((r < 0.46 * n) & (r > 0.16 * n)).astype(np.float32)
img = bpy.data.images.new("Leaf", n, n, alpha=True)
rgba = np.ones((n, n, 4), np.float32); rgba[..., 0] = 0.2; rgba[..., 2] = 0.1; rgba[..., 3] = alpha
img.pixels.foreach_set(rgba.ravel())
mat = bpy.data.materials.new("LeafCard"); mat.use_nodes = True
nodes = mat.node_tree.nodes
bsdf = next(nd for nd in nodes if nd.type == "BSDF_PRINCIPLED")
tex = nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
mat.node_tree.links.new(tex.outputs["Alpha"], bsdf.inputs["Alpha"])
if hasattr(mat, "surface_render_method"):
    mat.surface_render_method = "DITHERED"
else:
    mat.blend_method = "CLIP"; mat.alpha_threshold = 0.5
bpy.ops.mesh.primitive_plane_add(size=4.0, location=(0.0, 0.0, 0.0), rotation=(1.5707963, 0.0, 0.0))
card = bpy.context.object; card.name = "Card"; card.data.materials.append(mat)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
lo = bpy.data.objects.new("Sun", light); scene.collection.objects.link(lo); lo.rotation_euler = (0.9, 0.0, 0.3)
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 5.0
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, -6.0, 0.0); co.rotation_euler = (1.5707963, 0.0, 0.0)
set_world_color(scene, (0.1, 0.1, 0.1))
scene.render.film_transparent = True
scene.celbound.bands = 2; scene.celbound.bounces = 0
"""


@needs_bpy
def test_alpha_clip_mask_matches_cycles(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(80, 64)
scene.world = bpy.data.worlds.new("W")
{SCENE}
result, desc = core_render(scene)
m = next(m for m in desc.materials if m.name == "LeafCard")
out["mode"] = [m.alpha_mode, m.alpha_threshold, m.alpha, m.warning]
out["celbound"] = (result.image[..., 3] >= 0.5).tolist()
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 16; c.use_denoising = False; c.max_bounces = 0
render_exr(scene, "cycles.exr")
cy = read_image("cycles.exr")
out["cycles"] = (cy[..., 3] >= 0.5).tolist()
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", result.image); write_png(r"{tmp_path}/cycles.png", cy)
""",
        tmp_path,
        timeout=600,
    )
    assert out["mode"] == ["clip", 0.5, 1.0, None], out["mode"]
    mask, ref = np.array(out["celbound"]), np.array(out["cycles"])
    score = mask_iou(mask, ref)
    print("alpha-clip mask IoU vs Cycles:", score, int(mask.sum()), int(ref.sum()))
    assert 1500 < mask.sum() < 3500 and score >= 0.95, score
    assert not mask[32, 40] and not ref[32, 40]  # the hole in the middle


@needs_bpy
def test_out_of_range_alpha_warns_and_unlinked_alpha_drops_the_texture_alpha(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(80, 64)
scene.world = bpy.data.worlds.new("W")
{SCENE}
mat = bpy.data.materials["LeafCard"]
mat.node_tree.links.remove(bsdf.inputs["Alpha"].links[0])
from celbound_blender.export import material as M
plain = M.export_material(mat)
out["plain"] = [plain.alpha_mode, float(plain.texture[..., 3].min())]
bsdf.inputs["Alpha"].default_value = 0.25
if not hasattr(mat, "surface_render_method"):
    mat.blend_method = "HASHED"
half = M.export_material(mat)
out["half"] = [half.alpha_mode, half.alpha]
""",
        tmp_path,
    )
    assert out["plain"] == ["opaque", 1.0]  # Alpha unlinked and 1: the image's alpha is not the surface's
    # Hashed (3.4-4.1) and Dithered with a partial alpha (4.2+) render as their converged look: blended.
    assert out["half"] == ["blend", 0.25]


@needs_blender
def test_alpha_clip_in_blender_3_4(tmp_path):
    out = render_in_blender(
        tmp_path, f"""scene.world = bpy.data.worlds.new("W")\n{SCENE}""", 'out["alpha"] = px[..., 3].tolist()'
    )
    alpha = np.array(out["alpha"])
    card = alpha >= 0.5
    assert 1500 < card.sum() < 3500, card.sum()
    assert not card[32, 40]  # the hole
    assert not card[2, 18] and not card[61, 61]  # the clipped corners of the card (a disk remains)
    assert card[32, 40 + 14] and card[32, 40 - 14]  # the ring between them


@needs_bpy
def test_partial_alpha_renders_blended_with_clean_lines(tmp_path):
    # A Dithered (4.2+) card of alpha 0.4 in front of a white wall, outlines on: it renders as the blend of
    # its colour and the wall's, flat inside, with lines only along its border (a hashed sample a pixel left
    # noise and a line around every hole: more than a third of the card's pixels dark).
    out = run_bpy(
        """
scene = new_scene(80, 64)
scene.world = bpy.data.worlds.new("W")
set_world_color(scene, (0.1, 0.1, 0.1))
def card(name, color, alpha, y, size):
    mat = bpy.data.materials.new(name); mat.use_nodes = True
    bsdf = next(nd for nd in mat.node_tree.nodes if nd.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*color, 1.0); bsdf.inputs["Alpha"].default_value = alpha
    if hasattr(mat, "surface_render_method"):
        mat.surface_render_method = "DITHERED"
    else:
        mat.blend_method = "HASHED"
    bpy.ops.mesh.primitive_plane_add(size=size, location=(0.0, y, 0.0), rotation=(1.5707963, 0.0, 0.0))
    bpy.context.object.data.materials.append(mat)
card("Wall", (1.0, 1.0, 1.0), 1.0, 1.0, 10.0)
card("Glass", (0.0, 0.2, 1.0), 0.4, 0.0, 2.5)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
lo = bpy.data.objects.new("Sun", light); scene.collection.objects.link(lo); lo.rotation_euler = (1.5707963, 0.0, 0.0)
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 5.0
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, -6.0, 0.0); co.rotation_euler = (1.5707963, 0.0, 0.0)
scene.celbound.bands = 2; scene.celbound.bounces = 0; scene.celbound.outline = True
result, desc = core_render(scene)
out["mode"] = next(m.alpha_mode for m in desc.materials if m.name == "Glass")
img = result.image[..., :3]
inner = img[22:42, 30:50]  # inside the card (2.5 m of 5 m: pixels 20-60 across, 12-52 down), off its border
out["dark"] = float(np.mean(inner.max(axis=-1) < 0.05))
out["spread"] = float(np.ptp(inner, axis=(0, 1)).max())
out["inner"] = inner.mean(axis=(0, 1)).tolist()
out["wall"] = img[4, 4].tolist()
""",
        tmp_path,
    )
    assert out["mode"] == "blend", out
    assert out["dark"] == 0.0 and out["spread"] < 1e-4, out
    inner, wall = np.array(out["inner"]), np.array(out["wall"])
    assert inner[2] > inner[0] + 0.1 and inner[0] < wall[0] - 0.2, (
        out
    )  # bluer and darker in red than the wall
