"""Image Texture interpolation and extension (docs/guide.md, "Textures"), bpy wheel (Blender 4.5) against
Cycles: three planes under a sun straight down with a 4 x 4 checker: Closest + Repeat (uvs over [-0.5, 1.5]),
Linear + Repeat, Closest + Clip (uvs over [-0.5, 1.5]). Each plane's image divided by its brightest pixel
matches Cycles' within 0.05 in at least 97% of its pixels off texel edges (Cycles' pixel filter blends the
pixels an edge crosses; the edges fall on the same pixels)."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_texture_sampling_matches_cycles(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(144, 48)
img = bpy.data.images.new("Checker", 4, 4, float_buffer=True)
px = np.full((4, 4, 4), 1.0, dtype=np.float32)
px[(np.add.outer(np.arange(4), np.arange(4)) % 2) == 1, :3] = 0.2
img.pixels.foreach_set(px.ravel())
def plane(x, interpolation, extension, uv_scale):
    bpy.ops.mesh.primitive_plane_add(size=2.0, location=(x, 0.0, 0.0))
    me = bpy.context.object.data
    uv = np.empty(len(me.loops) * 2, dtype=np.float32); me.uv_layers.active.data.foreach_get("uv", uv)
    me.uv_layers.active.data.foreach_set("uv", ((uv - 0.5) * uv_scale + 0.5).astype(np.float32))
    m = bpy.data.materials.new(interpolation + extension); m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    tex = nodes.new("ShaderNodeTexImage"); tex.image = img
    tex.interpolation = interpolation; tex.extension = extension
    links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    me.materials.append(m)
plane(-2.2, "Closest", "REPEAT", 2.0)
plane(0.0, "Linear", "REPEAT", 1.0)
plane(2.2, "Closest", "CLIP", 2.0)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0; light.angle = 0.0
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=6.6)
scene.celbound.bands = 2; scene.celbound.bounces = 0; scene.celbound.outline = False
result, desc = core_render(scene)
out["sampling"] = sorted((m.texture_interpolation, m.texture_extension) for m in desc.materials)
cb = result.image[..., :3].mean(axis=-1)
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")[..., :3].mean(axis=-1)
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", result.image); write_png(r"{tmp_path}/cycles.png", read_image("cycles.exr"))
fractions = []
for x0 in (3, 51, 99):  # each plane's pixels: 2 m of 6.6 m is 43.6 pixels wide, centred at 24 + 48 k
    cols = slice(x0 + 2, x0 + 41)
    a, b = cb[6:42, cols], cy[6:42, cols]
    a, b = a / a.max(), b / b.max()
    # Cycles' pixel filter blends the pixels that a texel edge crosses; Celbound samples pixel centres.
    edge = near_steps(a, 0.05)
    fractions.append(float(np.mean((np.abs(a - b) < 0.05)[~edge])))
out["fractions"] = fractions
""",
        tmp_path,
        timeout=600,
    )
    print(
        "fraction of pixels within 0.05 of Cycles (closest+repeat, linear, closest+clip):", out["fractions"]
    )
    assert out["sampling"] == [["closest", "clip"], ["closest", "repeat"], ["linear", "repeat"]], out
    assert min(out["fractions"]) >= 0.97, out["fractions"]
