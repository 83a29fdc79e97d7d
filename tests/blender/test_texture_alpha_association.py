"""An Image Texture whose Alpha output is not linked gives its colour times its alpha, as Cycles does: it
keeps an image of straight alpha associated (a byte image's encoded values times alpha) and unassociates it
only for a node tree that reads the alpha, so a transparent texel, whatever RGB the PNG keeps under it, is
black. Celbound showed the straight colour. Emission-only planes of a 4 x 4 8-bit PNG whose alpha steps
from 0 to 1 (4 x 4 pixels a texel), Celbound's core against Cycles' render of the same scene (bpy wheel):
Alpha unlinked (associated) and a Channel Packed image (its alpha never touches the colour); with the
Alpha linked (the factor of a Mix Shader with a Transparent BSDF), the texture keeps the straight colour and
the emission glows through the clear part at its full strength (it was weighed by a constant 0.5: half as
bright as Cycles where the alpha is 1)."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

CASES = ("unlinked", "linked", "channel packed")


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
src = bpy.data.images.new("src", 4, 4, alpha=True); src.pixels.foreach_set(px.ravel())
src.filepath_raw = os.path.abspath("alpha.png"); src.file_format = "PNG"; src.save()
for k, case in enumerate(cases):
    img = bpy.data.images.load(os.path.abspath("alpha.png"), check_existing=False); img.name = case
    if case == "channel packed":
        img.alpha_mode = "CHANNEL_PACKED"
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(k - (len(cases) - 1) / 2, 0.0, 0.0))
    m = bpy.data.materials.new(case); m.use_nodes = True; nt = m.node_tree
    for n in list(nt.nodes):
        if n.type != "OUTPUT_MATERIAL":
            nt.nodes.remove(n)
    tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
    em = nt.nodes.new("ShaderNodeEmission"); nt.links.new(tex.outputs["Color"], em.inputs["Color"])
    surface = em.outputs[0]
    if case == "linked":  # Alpha read: the straight colour over the (black) world by alpha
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
diff = [np.abs(cb - cy)[1:15, 16 * k + 1:16 * k + 15][~edge[1:15, 16 * k + 1:16 * k + 15]] for k in range(len(cases))]
out["max"] = [float(d.max()) for d in diff]
out["kept"] = [int(len(d)) for d in diff]
# The transparent corner texel (alpha 0) of the unlinked and the packed planes.
out["darkest"] = [float(cb[1:15, 16 * k + 1:16 * k + 15].sum(-1).min()) for k in range(len(cases))]
# The linked plane's emission texture.
linked = next(m for m in desc.materials if m.name == "linked")
glow = linked.emission_texture
out["linked_rgb"] = [float(glow[..., c].min()) for c in range(3)] + [float(glow[..., c].max()) for c in range(3)]
""",
        tmp_path,
        timeout=600,
    )
    print(dict(zip(CASES, out["max"])), "pixels", out["kept"], out["warnings"])
    # Cycles rounds the associated byte values to 8 bits (one step: 1/255 of the encoded value).
    for case, worst in zip(CASES, out["max"]):
        assert worst < 0.01, (case, worst, out)
    assert min(out["kept"]) >= 50, out
    assert out["darkest"][0] == 0.0, out  # unlinked: the transparent texel is black
    assert out["darkest"][2] > 1.0, out  # channel packed: its colour as stored everywhere
    # Linked: the emission texture does not vary with the alpha (blending by the alpha weighs it) and keeps
    # the straight colour's hue.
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
