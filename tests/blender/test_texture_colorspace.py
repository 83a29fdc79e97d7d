"""Byte image textures in colour spaces other than sRGB, linear and Non-Color (Display P3, ACEScg, Linear
CIE-XYZ E, Rec.2020) read as Cycles reads them, converted to scene linear by Blender's OpenColorIO config
(they were read as linear): emission-only planes of a 4 x 4 8-bit PNG, 4 x 4 pixels a texel,
Celbound's core against Cycles' render of the same scene (bpy wheel), whose components below 0 (colours out of
Rec.709's gamut) count as 0: Celbound's texels are not negative. A tone-mapping space (AgX Base sRGB)
is not converted: the report names the material, the image and its colour space."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy

SPACES = ("Display P3", "ACEScg", "Linear CIE-XYZ E", "Rec.2020")


@needs_bpy
def test_byte_textures_convert_their_colour_space_as_cycles(tmp_path):
    out = run_bpy(
        f"""
import os
spaces = {SPACES!r}
scene = new_scene(16 * len(spaces), 16)
y, x = np.mgrid[0:4, 0:4]  # 4 x 4 texels, each 4 x 4 pixels
px = np.ones((4, 4, 4), np.float32)
px[..., 0] = (x + 0.5) / 4; px[..., 1] = (y + 0.5) / 4; px[..., 2] = ((5 * x + 3 * y) % 7 + 0.5) / 7
src = bpy.data.images.new("src", 4, 4); src.pixels.foreach_set(px.ravel())
src.filepath_raw = os.path.abspath("grad.png"); src.file_format = "PNG"; src.save()
def plane(x, space, name):
    img = bpy.data.images.load(os.path.abspath("grad.png"), check_existing=False); img.name = name
    img.colorspace_settings.name = space
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(x, 0.0, 0.0))
    m = bpy.data.materials.new(name); m.use_nodes = True; nt = m.node_tree
    for n in list(nt.nodes):
        if n.type != "OUTPUT_MATERIAL":
            nt.nodes.remove(n)
    tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
    em = nt.nodes.new("ShaderNodeEmission"); nt.links.new(tex.outputs["Color"], em.inputs["Color"])
    nt.links.new(em.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    bpy.context.object.data.materials.append(m)
    return bpy.context.object
for k, space in enumerate(spaces):
    plane(k - (len(spaces) - 1) / 2, space, space)
add_camera(scene, location=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), ortho_scale=float(len(spaces)))
scene.celbound.outline = False
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings) + [m.warning for m in desc.materials if m.warning]
cb = result.image[..., :3]
render_cycles_reference(scene, "cycles.exr", samples=4)
cy = np.maximum(read_image("cycles.exr")[..., :3], 0.0)  # out of Rec.709's gamut: Celbound's texels are >= 0
# Each plane's pixels off its border and its texels' edges (where Cycles' pixel filter blends them).
edge = near_steps(cy, 1e-3) | near_steps(cb, 1e-3)
diff = [np.abs(cb - cy)[1:15, 16 * k + 1:16 * k + 15][~edge[1:15, 16 * k + 1:16 * k + 15]] for k in range(len(spaces))]
out["median"] = [float(np.median(d)) for d in diff]
out["max"] = [float(d.max()) for d in diff]
out["kept"] = [int(len(d)) for d in diff]
# A tone-mapping space: read by its display's encoding, named in the report.
scene.render.engine = "CELBOUND"
agx = plane(9.0, "AgX Base sRGB", "Tonemapped")
_, desc = core_render(scene)
out["agx"] = [m.warning for m in desc.materials if m.warning]
""",
        tmp_path,
        timeout=600,
    )
    print(dict(zip(SPACES, out["median"])), "max", dict(zip(SPACES, out["max"])), "pixels", out["kept"])
    assert not [w for w in out["warnings"] if "colour space" in w], out
    for space, median, worst in zip(SPACES, out["median"], out["max"]):
        assert median < 0.002 and worst < 0.01, (space, median, worst)
    assert min(out["kept"]) >= 50, out
    assert any(
        "material 'Tonemapped'" in w and "image 'Tonemapped'" in w and "'AgX Base sRGB'" in w
        for w in out["agx"]
    ), out
