"""EEVEE toon set-ups (docs/guide.md, "Material properties"): a Diffuse BSDF → Shader to RGB → Color Ramp →
Emission (or straight into Surface) renders with the ramp's bands, bpy wheel (Blender 4.5). Shader to RGB is
EEVEE's only, so the reference is what that node computes, made from Cycles: the same spheres with the
Diffuse BSDF into Surface (its shaded colour, direct light of a sun and hard shadows), the ramp applied to
the luminance of each pixel in numpy. Two spheres: a white BSDF under a two-stop Constant ramp, and a grey
(0.5) one under a three-stop ramp (the stops' lighting levels are position / albedo; three colours, one a
band). Celbound's image matches the reference within 0.02 on at least 97% of each sphere's pixels off band
edges and outlines (Cycles' pixel filter blends the pixels an edge crosses; Celbound samples their centres);
a linear ramp of two stops gives a soft edge as wide as the stops' gap."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

RAMPS = {
    "White": dict(albedo=1.0, stops=[(0.0, (0.1, 0.05, 0.3)), (0.4, (0.9, 0.5, 0.3))], emission=True),
    "Grey": dict(
        albedo=0.5,
        stops=[(0.0, (0.05, 0.2, 0.1)), (0.1, (0.2, 0.6, 0.3)), (0.25, (0.8, 0.9, 0.6))],
        emission=False,
    ),
}


@needs_bpy
def test_toon_ramp_bands_match_the_shaded_reference(tmp_path):
    out = run_bpy(
        f"""
RAMPS = {RAMPS!r}
scene = new_scene(160, 80)
materials = {{}}
for x, (name, r) in zip((-1.2, 1.2), RAMPS.items()):
    m = bpy.data.materials.new(name); m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    for n in list(nodes):
        if n.type != "OUTPUT_MATERIAL": nodes.remove(n)
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    diffuse = nodes.new("ShaderNodeBsdfDiffuse"); diffuse.inputs["Color"].default_value = (r["albedo"],) * 3 + (1.0,)
    diffuse.inputs["Roughness"].default_value = 0.0
    to_rgb = nodes.new("ShaderNodeShaderToRGB"); ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.interpolation = "CONSTANT"
    while len(ramp.color_ramp.elements) < len(r["stops"]): ramp.color_ramp.elements.new(0.99)
    for e, (p, c) in zip(ramp.color_ramp.elements, r["stops"]): e.position = p; e.color = (*c, 1.0)
    links.new(diffuse.outputs[0], to_rgb.inputs[0]); links.new(to_rgb.outputs["Color"], ramp.inputs["Fac"])
    if r["emission"]:
        emission = nodes.new("ShaderNodeEmission"); links.new(ramp.outputs["Color"], emission.inputs["Color"])
        links.new(emission.outputs[0], output.inputs["Surface"])
    else:
        links.new(ramp.outputs["Color"], output.inputs["Surface"])
    materials[name] = (m, diffuse, output, ramp)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(x, 0.0, 0.0), segments=64, ring_count=32)
    bpy.ops.object.shade_smooth(); bpy.context.object.data.materials.append(m)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 2.5; light.angle = 0.0
lo = bpy.data.objects.new("Sun", light); scene.collection.objects.link(lo); lo.rotation_euler = (1.0, 0.0, 0.9)
add_camera(scene, (0.0, -8.0, 0.0), (0.0, 0.0, 0.0), ortho_scale=4.8)
scene.celbound.bounces = 0; scene.celbound.outline = False
result, desc = core_render(scene)
out["materials"] = {{m.name: [m.thresholds, m.band_colors, m.shade_color, m.base_color, m.softness] for m in desc.materials}}
cb = result.image[..., :3]
for m, diffuse, output, ramp in materials.values():
    m.node_tree.links.new(diffuse.outputs[0], output.inputs["Surface"])
render_cycles_reference(scene, "cycles.exr")
shaded = read_image("cycles.exr")[..., :3]
factor = shaded @ np.array([0.2126, 0.7152, 0.0722])
reference = np.zeros_like(cb)
halves = {{"White": slice(0, 80), "Grey": slice(80, 160)}}
fractions = {{}}
for name, r in RAMPS.items():
    cols = halves[name]
    stops = r["stops"]
    band = np.searchsorted([p for p, _ in stops[1:]], factor[:, cols], side="right")
    reference[:, cols] = np.array([c for _, c in stops])[band]
    sphere = result.passes["object"][:, cols] >= 0
    inner = sphere & ~near_steps(band, 0.0)  # off band edges
    inner[1:-1] &= sphere[:-2] & sphere[2:]  # off the silhouette too
    close = np.abs(cb[:, cols] - reference[:, cols]).max(axis=-1) < 0.02
    fractions[name] = [float(close[inner].mean()), int(inner.sum()), len(np.unique(band[sphere]))]
out["fractions"] = fractions
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", cb); write_png(r"{tmp_path}/reference.png", reference)
# A linear ramp of two stops: a soft edge centred between them, as wide as their gap.
scene.render.engine = "CELBOUND"
m, diffuse, output, ramp = materials["White"]
emission = next(n for n in m.node_tree.nodes if n.type == "EMISSION")
m.node_tree.links.new(emission.outputs[0], output.inputs["Surface"])
ramp.color_ramp.interpolation = "LINEAR"; ramp.color_ramp.elements[0].position = 0.3; ramp.color_ramp.elements[1].position = 0.5
result, desc = core_render(scene)
out["linear"] = next([d.thresholds, d.softness, d.warning] for d in desc.materials if d.name == "White")
""",
        tmp_path,
        timeout=600,
    )
    materials = out["materials"]
    print("fraction within 0.02 of the reference, pixels, bands:", out["fractions"])
    white, grey = materials["White"], materials["Grey"]
    assert np.allclose(white[0], [0.4]) and white[1] is None and np.allclose(white[2], (0.1, 0.05, 0.3)), (
        white
    )
    assert np.allclose(white[3], (0.9, 0.5, 0.3)), white
    assert np.allclose(grey[0], [0.2, 0.5]) and np.allclose(
        grey[1], [c for _, c in RAMPS["Grey"]["stops"]]
    ), grey
    for name, (fraction, pixels, bands) in out["fractions"].items():
        assert bands == len(RAMPS[name]["stops"]) and pixels > 1000, out["fractions"]
        assert fraction >= 0.97, out["fractions"]
    thresholds, softness, warning = out["linear"]
    assert np.allclose(thresholds, [0.4]) and np.isclose(softness, 0.2) and warning is None, out["linear"]


@needs_bpy
def test_a_ramp_times_a_texture_and_set_ups_not_followed(tmp_path):
    # A Multiply mix after the ramp: the bands keep the ramp's colours (times the mix's other colour) and the
    # texture multiplies them, as Celbound's texture multiplies the band colour. A Math node between Shader
    # to RGB and the ramp is not followed: the report says so.
    out = run_bpy(
        """
scene = new_scene(32, 32)
def toon(name, between=None, mix=None):
    m = bpy.data.materials.new(name); m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    for n in list(nodes):
        if n.type != "OUTPUT_MATERIAL": nodes.remove(n)
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    diffuse, to_rgb, ramp = nodes.new("ShaderNodeBsdfDiffuse"), nodes.new("ShaderNodeShaderToRGB"), nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.interpolation = "CONSTANT"; ramp.color_ramp.elements[1].position = 0.3
    ramp.color_ramp.elements[0].color = (0.2, 0.2, 0.6, 1.0); ramp.color_ramp.elements[1].color = (0.8, 0.8, 1.0, 1.0)
    diffuse.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    links.new(diffuse.outputs[0], to_rgb.inputs[0])
    fac = to_rgb.outputs["Color"]
    if between is not None:
        node = nodes.new(between); links.new(fac, node.inputs[0]); fac = node.outputs[0]
    links.new(fac, ramp.inputs["Fac"])
    colour = ramp.outputs["Color"]
    if mix is not None:
        mixer = nodes.new("ShaderNodeMix"); mixer.data_type = "RGBA"; mixer.blend_type = "MULTIPLY"
        mixer.inputs[0].default_value = 1.0
        rgba = [s for s in mixer.inputs if s.type == "RGBA"]
        links.new(colour, rgba[0])
        if mix == "texture":
            tex = nodes.new("ShaderNodeTexImage"); tex.image = bpy.data.images.new("Stripes", 4, 4)
            links.new(tex.outputs["Color"], rgba[1])
        else:
            rgba[1].default_value = (0.5, 1.0, 1.0, 1.0)
        colour = mixer.outputs[2]
    links.new(colour, output.inputs["Surface"])
    return m
from celbound_blender.export import material as M
textured, tinted, math_between = M.export_material(toon("Textured", mix="texture")), M.export_material(toon("Tinted", mix="colour")), M.export_material(toon("Math", between="ShaderNodeMath"))
out["textured"] = [textured.thresholds, textured.shade_color, textured.base_color, textured.texture is not None, textured.warning]
out["tinted"] = [tinted.thresholds, tinted.shade_color, tinted.base_color, tinted.texture is None]
out["math"] = [math_between.thresholds, math_between.warning]
""",
        tmp_path,
    )
    thresholds, shade, base, has_texture, warning = out["textured"]
    assert (
        np.allclose(thresholds, [0.3])
        and np.allclose(shade, (0.2, 0.2, 0.6))
        and np.allclose(base, (0.8, 0.8, 1.0))
    )
    assert has_texture and warning is None, out
    thresholds, shade, base, no_texture = out["tinted"]
    assert np.allclose(shade, (0.1, 0.2, 0.6)) and np.allclose(base, (0.4, 0.8, 1.0)) and no_texture, out
    assert out["math"][0] is None and "Shader to RGB" in out["math"][1], out
