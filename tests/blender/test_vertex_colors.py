"""Vertex colours (docs/guide.md, "Vertex colours"): a Color Attribute node into a Diffuse BSDF's colour, alone
(plane A, red corners on the left, green on the right) and multiplied with an image (plane B, a Mix / MixRGB
node in Multiply mode over an image whose top half is (0.2, 1, 1), its bottom white). Under one white sun straight down, the lit band's colour
/ (R+G+B) is Cycles' at every probe point within 0.02 (bpy wheel, Blender 4.5: Mix node) and, in Debian's
``blender -b`` (3.4: legacy MixRGB node and a point-domain attribute), the colours set within 0.02."""

from __future__ import annotations


import numpy as np

from .conftest import needs_blender, needs_bpy, render_in_blender, run_bpy

# The scene, for both Blender versions: {mix} is "MIX" (4.5's Mix node) or "MIX_RGB" (3.4's legacy node),
# {domain} the colour attribute's domain.
SCENE = """
scene.render.resolution_x, scene.render.resolution_y = 96, 48
def colored_plane(name, x, mix):
    bpy.ops.mesh.primitive_plane_add(size=2.0, location=(x, 0.0, 0.0))
    ob = bpy.context.object; ob.name = name
    me = ob.data
    attr = me.color_attributes.new("Col", "BYTE_COLOR", "{domain}")
    n = len(attr.data)
    xs = np.array([v.co.x for v in me.vertices])
    if "{domain}" == "CORNER":
        xs = xs[[l.vertex_index for l in me.loops]]
    cols = np.where(xs[:, None] < 0, [[1.0, 0.0, 0.0, 1.0]], [[0.0, 1.0, 0.0, 1.0]]).astype(np.float32)
    attr.data.foreach_set("color", cols.ravel())
    mat = bpy.data.materials.new(name); mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for nd in list(nodes):
        if nd.type != "OUTPUT_MATERIAL": nodes.remove(nd)
    out = next(nd for nd in nodes if nd.type == "OUTPUT_MATERIAL")
    bsdf = nodes.new("ShaderNodeBsdfDiffuse"); bsdf.inputs["Roughness"].default_value = 0.0
    links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    vc = nodes.new("ShaderNodeVertexColor"); vc.layer_name = "Col"
    if not mix:
        links.new(vc.outputs["Color"], bsdf.inputs["Color"])
    else:
        img = bpy.data.images.new("Tex", 4, 4, float_buffer=True)
        px = np.ones((4, 4, 4), dtype=np.float32); px[2:, :, 0] = 0.2  # top half cyan-white, bottom white
        img.pixels.foreach_set(px.ravel())
        tex = nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
        if mix == "MIX":
            m = nodes.new("ShaderNodeMix"); m.data_type = "RGBA"; m.blend_type = "MULTIPLY"
            m.inputs[0].default_value = 1.0
            links.new(tex.outputs["Color"], m.inputs[6]); links.new(vc.outputs["Color"], m.inputs[7])
            links.new(m.outputs[2], bsdf.inputs["Color"])
        else:
            m = nodes.new("ShaderNodeMixRGB"); m.blend_type = "MULTIPLY"; m.inputs["Fac"].default_value = 1.0
            links.new(tex.outputs["Color"], m.inputs["Color1"]); links.new(vc.outputs["Color"], m.inputs["Color2"])
            links.new(m.outputs["Color"], bsdf.inputs["Color"])
    me.materials.append(mat)
colored_plane("A", -1.1, None)
colored_plane("B", 1.1, "{mix}")
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0; light.angle = 0.0
lo = bpy.data.objects.new("Sun", light); scene.collection.objects.link(lo)
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 4.6
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, 0.0, 5.0)
cb = scene.celbound
cb.bands = 2; cb.bounces = 0; cb.outline = False
"""

# Probe pixels (row, column) in the 96 x 48 image: across plane A and over both image halves of plane B.
PROBES = [(24, c) for c in range(6, 44, 4)] + [(r, c) for r in (14, 34) for c in range(54, 92, 4)]


def expected(row, col):
    """The colour set at a probe (3.4 test): red→green across each plane, times the image on plane B."""
    x = (col + 0.5) / 96 * 4.6 - 2.3
    u = (x + 1.1 if col < 48 else x - 1.1) / 2.0 + 0.5
    c = np.array([1.0 - u, u, 0.0])
    if col >= 48 and row < 24:
        c = c * (0.2, 1.0, 1.0)
    return c


def ratio(c):
    c = np.asarray(c, dtype=np.float64)
    return c / c.sum(axis=-1, keepdims=True)


@needs_bpy
def test_vertex_colours_match_cycles(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(96, 48)
{SCENE.format(mix="MIX", domain="CORNER")}
result, desc = core_render(scene)
probes = {PROBES!r}
band = result.passes["band"]
out["lit"] = [bool(band[r, c] == 1) for r, c in probes]
out["celbound"] = [result.image[r, c, :3].tolist() for r, c in probes]
out["colored"] = [desc.meshes[i.mesh].colors is not None for i in desc.instances]
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")
out["cycles"] = [cy[r, c, :3].tolist() for r, c in probes]
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", result.image); write_png(r"{tmp_path}/cycles.png", cy)
""",
        tmp_path,
        timeout=600,
    )
    assert out["colored"] == [True, True], out
    assert all(out["lit"]), out
    diff = np.abs(ratio(out["celbound"]) - ratio(out["cycles"])).max()
    print("max |rgb/sum - cycles| =", diff)
    assert diff < 0.02, (diff, out)


@needs_blender
def test_vertex_colours_in_blender_3_4(tmp_path):
    setup = f"""
scene.view_settings.view_transform = "Standard"
w = bpy.data.worlds.new("W"); w.color = (0, 0, 0); scene.world = w
{SCENE.format(mix="MIX_RGB", domain="POINT")}
"""
    out = render_in_blender(
        tmp_path, setup, f'out["probes"] = [px[r, c, :3].tolist() for r, c in {PROBES!r}]'
    )
    got = out["probes"]
    want = [expected(r, c) for r, c in PROBES]
    diff = np.abs(ratio(got) - ratio(want)).max()
    print("max |rgb/sum - set| =", diff)
    assert diff < 0.02, (diff, got)
