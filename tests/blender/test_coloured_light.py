"""Coloured light (docs/guide.md, "Coloured light"): one orange sun and a blue world over a white diffuse
plane with a black cube casting a shadow. The lit band's hue is Cycles' hue of the lit plane and the shade
band's is Cycles' hue in the shadow (the world's), each channel of colour / luminance within 2%: in the bpy
wheel (Blender 4.5, against Cycles) and in Debian's ``blender -b`` (3.4, against the colours set)."""

from __future__ import annotations

import math


from .conftest import needs_blender, needs_bpy, render_in_blender, run_bpy

SUN, WORLD = (1.0, 0.45, 0.15), (0.15, 0.3, 1.0)

SCENE = f"""
ws = bpy.data.worlds.new("W"); scene.world = ws
ws.use_nodes = True
bg = next(n for n in ws.node_tree.nodes if n.type == "BACKGROUND")
bg.inputs["Color"].default_value = (*{WORLD!r}, 1.0); bg.inputs["Strength"].default_value = 0.3
ws.color = {WORLD!r}
bpy.ops.mesh.primitive_plane_add(size=12.0)
bpy.context.object.data.materials.append(white)
bpy.ops.mesh.primitive_cube_add(size=1.2, location=(0.0, 1.2, 1.2))
bpy.context.object.data.materials.append(black)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0; light.angle = 0.0; light.color = {SUN!r}
ob = bpy.data.objects.new("Sun", light); scene.collection.objects.link(ob)
ob.rotation_euler = (0.6, 0.0, 0.0)
cam = bpy.data.cameras.new("C"); cam.type = "ORTHO"; cam.ortho_scale = 6.0
co = bpy.data.objects.new("C", cam); scene.collection.objects.link(co); scene.camera = co
co.location = (0.0, 0.0, 10.0)
cb = scene.celbound
cb.bands = 2; cb.bounces = 0; cb.outline = False
"""

ANALYSE = """
def chroma(c):
    return c / (0.2126 * c[..., 0:1] + 0.7152 * c[..., 1:2] + 0.0722 * c[..., 2:3])
"""


def luminance_chroma(c):
    y = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
    return [x / y for x in c]


def close(a, b, tol=0.02):
    return all(abs(x / y - 1.0) < tol for x, y in zip(a, b))


@needs_bpy
def test_coloured_sun_hue_matches_cycles(tmp_path):
    out = run_bpy(
        f"""
scene = new_scene(48, 48)
white = diffuse_material("White"); black = diffuse_material("Black", (0.0, 0.0, 0.0))
{SCENE}
{ANALYSE}
result, desc = core_render(scene)
band = result.passes["band"]
img = result.image[..., :3].astype(np.float64)
plane = img.sum(axis=-1) > 1e-3  # the plane, not the black cube
lit, shade = plane & (band == 1), plane & (band == 0)
out["lit"] = np.median(chroma(img[lit]), axis=0); out["shade"] = np.median(chroma(img[shade]), axis=0)
out["n"] = [int(lit.sum()), int(shade.sum())]
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 64; c.use_denoising = False
c.max_bounces = 1; c.diffuse_bounces = 1; c.glossy_bounces = 0
c.filter_width = 0.01; c.pixel_filter_type = "BOX"
render_exr(scene, "cycles.exr")
cy = read_image("cycles.exr")[..., :3].astype(np.float64)
out["cycles_lit"] = np.median(chroma(cy[lit]), axis=0)
out["cycles_shade"] = np.median(chroma(cy[shade]), axis=0)
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", result.image); write_png(r"{tmp_path}/cycles.png", read_image("cycles.exr"))
""",
        tmp_path,
        timeout=600,
    )
    print(out)
    assert out["n"][0] > 200 and out["n"][1] > 50, out
    assert close(out["lit"], out["cycles_lit"]), out
    assert close(out["shade"], out["cycles_shade"]), out
    assert close(out["shade"], luminance_chroma(WORLD)), out


@needs_blender
def test_coloured_sun_in_blender_3_4(tmp_path):
    setup = f"""
scene.render.resolution_x = scene.render.resolution_y = 48
scene.view_settings.view_transform = "Standard"
white = bpy.data.materials.new("White"); white.diffuse_color = (1, 1, 1, 1)
black = bpy.data.materials.new("Black"); black.diffuse_color = (0, 0, 0, 1)
{SCENE}
{ANALYSE}
"""
    analyse = """
rgb = px.reshape(-1, 4)[:, :3]
bright = rgb[rgb.sum(axis=-1) > 0.6 * rgb.sum(axis=-1).max()]
out = {"lit": chroma(bright).mean(axis=0).tolist(), "n": int(len(bright))}
"""
    out = render_in_blender(tmp_path, setup, analyse)
    assert out["n"] > 200, out
    assert close(
        out["lit"],
        luminance_chroma([s * 3.0 * math.cos(0.6) / math.pi + w * 0.3 for s, w in zip(SUN, WORLD)]),
    ), out
