"""An Image Texture's Color output as Cycles gives it. Blender holds a byte image with straight alpha and a
float image associated, whatever the file holds; Cycles keeps every image associated and unassociates the
colour only for a node tree that reads the Alpha output. So a byte image whose Alpha is not linked gives
colour × alpha (a byte image's encoded values times alpha): a transparent texel, whatever RGB the PNG keeps
under it, is black — Celbound showed the straight colour, of a Premultiplied PNG too. A float image whose
Alpha is linked gives colour ÷ alpha — Celbound kept the associated colour, dark at every soft edge (and
multiplied a Straight EXR's by its alpha again). Emission-only planes of 4 x 4 images whose alpha steps from
0 to 1 (4 x 4 pixels a texel), Celbound's core against Cycles' render of the same scene (bpy wheel): 8-bit
PNGs, Straight and Premultiplied, and an EXR, Premultiplied (as Blender loads one) and Straight, with the
Alpha unlinked and linked (the factor of a Mix Shader with a Transparent BSDF), and a Channel Packed PNG (its
alpha never touches the colour). With the Alpha linked the emission glows through the clear part at its
full strength (it was weighed by a constant 0.5: half as bright as Cycles where the alpha is 1)."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

# (name, file, alpha mode, Alpha output linked, the render it must match: Cycles' or Celbound's of a case)
# — linked "mix": the factor of a Mix Shader with a Transparent BSDF; "glow": the Emission's colour.
CASES = (
    ("unlinked", "straight.png", "STRAIGHT", None, ("cycles", "unlinked")),
    ("linked", "straight.png", "STRAIGHT", "mix", ("cycles", "linked")),
    ("channel packed", "straight.png", "CHANNEL_PACKED", None, ("cycles", "channel packed")),
    ("exr", "premul.exr", "PREMUL", None, ("cycles", "exr")),
    ("exr linked", "premul.exr", "PREMUL", "mix", ("cycles", "exr linked")),
    # The Alpha mode against the file's convention: Blender converts on loading (Celbound, as EEVEE, draws
    # the image the mode says the file holds); Cycles 4.5 reads a PNG as straight and an EXR as associated
    # whatever the mode. The PNG of colour × alpha so marked looks as the straight PNG does in Cycles; the
    # EXR so marked looks the same whether its alpha is read or not (Cycles: both the file's colour).
    ("premultiplied", "premul.png", "PREMUL", None, ("cycles", "unlinked")),
    ("premultiplied linked", "premul.png", "PREMUL", "mix", ("cycles", "linked")),
    ("exr straight", "straight.exr", "STRAIGHT", None, ("celbound", "exr straight linked")),
    ("exr straight linked", "straight.exr", "STRAIGHT", "mix", None),
    ("exr alpha", "straight.exr", "STRAIGHT", "glow", None),
)


@needs_bpy
def test_texture_colour_is_associated_where_its_alpha_is_not_read(tmp_path):
    out = run_bpy(
        f"""
import os
cases = {CASES!r}
scene = new_scene(16 * len(cases), 16)
y, x = np.mgrid[0:4, 0:4]
px = np.ones((4, 4, 4), np.float32)
px[..., 0], px[..., 1], px[..., 2] = 0.2, 0.6, 0.9
px[..., 3] = (x + 4 * y) / 15.0  # 16 alphas from 0 to 1
associated = px.copy(); associated[..., :3] *= px[..., 3:]
settings = scene.render.image_settings
settings.file_format, settings.color_depth, settings.color_mode = "OPEN_EXR", "32", "RGBA"
for name, pixels in (("straight", px), ("premul", associated)):
    src = bpy.data.images.new(name, 4, 4, alpha=True)
    src.pixels.foreach_set(pixels.ravel())
    src.filepath_raw = os.path.abspath(f"{{name}}.png"); src.file_format = "PNG"; src.save()
    # A float image's save() writes its (sRGB) encoding; save_render writes the values as they are: linear.
    src = bpy.data.images.new(name, 4, 4, alpha=True, float_buffer=True)
    src.pixels.foreach_set(pixels.ravel())
    src.save_render(os.path.abspath(f"{{name}}.exr"), scene=scene)
for k, (case, path, mode, linked, _) in enumerate(cases):
    img = bpy.data.images.load(os.path.abspath(path), check_existing=False)
    img.name, img.alpha_mode = case, mode
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(k - (len(cases) - 1) / 2, 0.0, 0.0))
    m = bpy.data.materials.new(case); m.use_nodes = True; nt = m.node_tree
    for n in list(nt.nodes):
        if n.type != "OUTPUT_MATERIAL":
            nt.nodes.remove(n)
    tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
    em = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(tex.outputs["Alpha" if linked == "glow" else "Color"], em.inputs["Color"])
    surface = em.outputs[0]
    if linked == "mix":  # Alpha read: the unassociated colour over the (black) world by alpha
        clear = nt.nodes.new("ShaderNodeBsdfTransparent"); mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(tex.outputs["Alpha"], mix.inputs["Fac"])
        nt.links.new(clear.outputs[0], mix.inputs[1]); nt.links.new(em.outputs[0], mix.inputs[2])
        surface = mix.outputs[0]
    nt.links.new(surface, nt.nodes["Material Output"].inputs["Surface"])
    bpy.context.object.data.materials.append(m)
add_camera(scene, location=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), ortho_scale=float(len(cases)))
scene.celbound.outline = False
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings) + [m.warning for m in desc.materials if m.warning]
cb = result.image[..., :3]
render_cycles_reference(scene, "cycles.exr", samples=4)
cy = read_image("cycles.exr")[..., :3]
edge = near_steps(cy, 1e-3) | near_steps(cb, 1e-3)
index = {{c[0]: k for k, c in enumerate(cases)}}
inner = lambda image, k: image[1:15, 16 * k + 1:16 * k + 15]
out["max"], out["kept"] = [], []
for k, (*_, match) in enumerate(cases):
    if match is None:
        continue
    engine, reference = match
    r = index[reference]
    ref = inner(cy if engine == "cycles" else cb, r)
    skip = inner(edge, k) | inner(edge, r)
    out["max"].append(float(np.abs(inner(cb, k) - ref)[~skip].max()))
    out["kept"].append(int((~skip).sum()))
# The Straight EXR drawn associated: Cycles' reading of the file's colour times the alpha (Cycles' too).
straight = index["exr straight"]
skip = inner(edge, straight) | inner(edge, index["exr alpha"])
associated = inner(cy, straight) * inner(cy, index["exr alpha"])
out["straight_exr"] = float(np.abs(inner(cb, straight) - associated)[~skip].max())
# The transparent corner texel (alpha 0) of each plane.
out["darkest"] = [float(cb[1:15, 16 * k + 1:16 * k + 15].sum(-1).min()) for k in range(len(cases))]
# The straight PNG's emission texture, its Alpha linked.
glow = np.asarray(next(m for m in desc.materials if m.name == "linked").emission_texture)
out["linked_rgb"] = [float(glow[..., c].min()) for c in range(3)] + [float(glow[..., c].max()) for c in range(3)]
""",
        tmp_path,
        timeout=600,
    )
    names = [case for case, *_ in CASES]
    compared = [case for case, *_, match in CASES if match is not None]
    print(dict(zip(compared, out["max"])), "pixels", out["kept"], out["warnings"])
    # Cycles rounds the associated byte values to 8 bits (one step: 1/255 of the encoded value); the
    # premultiplied PNG's bytes are colour × alpha rounded, which Blender divides on loading.
    for case, worst in zip(compared, out["max"]):
        assert worst < 0.01, (case, worst, out)
    assert min(out["kept"]) >= 50, out
    assert out["straight_exr"] < 1e-4, out
    darkest = dict(zip(names, out["darkest"]))
    assert darkest["unlinked"] == 0.0, out  # the transparent texel is black
    assert darkest["channel packed"] > 1.0, out  # its colour as stored everywhere
    # Linked: the straight PNG's emission texture holds the straight colour (its hue; the Mix Shader's
    # weight scales it), whatever the alpha: blending by the alpha weighs it.
    lo, hi = np.array(out["linked_rgb"][:3]), np.array(out["linked_rgb"][3:])
    straight = np.array([((c + 0.055) / 1.055) ** 2.4 for c in (0.2, 0.6, 0.9)])
    assert np.allclose(lo, hi) and np.allclose(lo / lo.sum(), straight / straight.sum(), atol=0.002), out


@needs_bpy
def test_an_image_of_alpha_none_cuts_no_holes(tmp_path):
    """Alpha: None ignores the image's alpha (Cycles, EEVEE). A file image so set loads without it, but one
    made in memory (pixels set by a script, a bake) keeps its buffer's alpha, which cut holes through the
    material where its Alpha output feeds the BSDF's."""
    out = run_bpy(
        """
from celbound_blender.export.material import export_material
img = bpy.data.images.new("baked", 4, 4, alpha=True)
px = np.ones((4, 4, 4), np.float32); px[:, :2, 3] = 0.0
img.pixels.foreach_set(px.ravel())
mat = principled_material("Card", (1.0, 1.0, 1.0))
nt = mat.node_tree
tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img
bsdf = next(n for n in nt.nodes if n.type == "BSDF_PRINCIPLED")
nt.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
nt.links.new(tex.outputs["Alpha"], bsdf.inputs["Alpha"])
out["straight"] = export_material(mat).alpha_mode
img.alpha_mode = "NONE"
d = export_material(mat)
out["none"] = d.alpha_mode
out["alpha"] = float(d.texture[..., 3].min())
""",
        tmp_path,
    )
    assert out["straight"] != "opaque", out  # test set-up: the alpha cuts holes while it counts
    assert out["none"] == "opaque" and out["alpha"] == 1.0, out
