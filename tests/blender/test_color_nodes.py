"""Colour nodes between an Image Texture (or constants) and a Base Color (docs/guide.md, "Materials"), bpy
wheel (Blender 4.5, and 5.0 in its pass) against Cycles: 37 planes side by side, each with its own chain
(every Mix blend mode, legacy MixRGB, Hue/Saturation/Value, Invert, Gamma (0 too), Bright/Contrast, Color
Ramps (a Fac just past a Constant ramp's stop), RGB Curves, Separate/Combine Color in HSV, Math, Map Range,
Clamp, a node group, a muted node, a Reroute, a muted link behind one, outputs shared by 2^24 paths, Object
Info's Location into a value and Random of a non-ASCII name, constant chains). The same chain also feeds an Emission shader, which Cycles renders: its pixel at each
texel's centre is the chain's value there, exactly what the export must give (the baked texture times the
base colour, or the base colour of a constant chain). Then Celbound renders the planes under a sun: each
plane's lit colour follows its export."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy

TEXELS = 4  # a 4 x 4 texture
PIXELS = 16  # a plane's side in pixels: 4 per texel, sampled 1.5 px off texel edges

# Shared by the scripts of the chain tests: a material whose chain feeds its BSDF's Base Color and an
# Emission shader (for Cycles: to_emission makes that the surface), a row of n planes under a sun straight
# down seen by an orthographic camera, one plane's pixels per texel-sized square.
CHAIN_SCENE = """
def chain_material(name, build):
    m = bpy.data.materials.new(name); m.use_nodes = True
    nt = m.node_tree
    bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    result = build(nt)
    nt.links.new(result, bsdf.inputs["Base Color"])
    nt.links.new(result, nt.nodes.new("ShaderNodeEmission").inputs["Color"])
    return m

def light_and_camera(scene, n):
    light = bpy.data.lights.new("Sun", "SUN"); light.energy = 2.0; light.angle = 0.0
    scene.collection.objects.link(bpy.data.objects.new("Sun", light))
    add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=float(n))
    scene.celbound.bands = 2; scene.celbound.bounces = 0; scene.celbound.outline = False

def to_emission():
    for m in bpy.data.materials:
        nt = m.node_tree
        nt.links.new(next(x for x in nt.nodes if x.type == "EMISSION").outputs[0],
                     next(x for x in nt.nodes if x.type == "OUTPUT_MATERIAL").inputs["Surface"])
    bpy.data.objects["Sun"].hide_render = True
"""


@needs_bpy
def test_color_node_chains_match_cycles(tmp_path):
    out = run_bpy(
        f"""
{CHAIN_SCENE}
def by_id(sockets, identifier):
    return next(s for s in sockets if s.identifier == identifier)

scene = new_scene({PIXELS}, {PIXELS})  # a fresh file first: it drops the image and group made before
rng = np.random.default_rng(7)
px = np.ones(({TEXELS}, {TEXELS}, 4), dtype=np.float32)
px[..., :3] = rng.uniform(0.0, 1.0, ({TEXELS}, {TEXELS}, 3))
px[0, 0, :3], px[0, 1, :3], px[1, 0, :3], px[1, 1, :3] = (0, 0, 0), (1, 1, 1), (1.3, 0.5, 0.0), (0.5, 0.5, 0.5)
img = bpy.data.images.new("Texels", {TEXELS}, {TEXELS}, float_buffer=True)
img.pixels.foreach_set(px[::-1].ravel())  # Blender's rows bottom first

def image(nt):
    tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
    return tex.outputs["Color"]

def mix(nt, blend, a, b, fac=0.7, legacy=False, clamp=False):
    if legacy:
        node = nt.nodes.new("ShaderNodeMixRGB"); node.blend_type = blend; node.use_clamp = clamp
        ins, result = [node.inputs["Fac"], node.inputs["Color1"], node.inputs["Color2"]], node.outputs[0]
    else:
        sockets, result = rgba_mix(nt, blend)
        result.node.clamp_result = clamp
        ins = [sockets[i] for i in ("Factor_Float", "A_Color", "B_Color")]
    ins[0].default_value = fac
    for sock, value in zip(ins[1:], (a, b)):
        if isinstance(value, tuple): sock.default_value = (*value, 1.0)
        else: nt.links.new(value, sock)
    return result

def node(nt, kind, inputs=(), **settings):
    n = nt.nodes.new(kind)
    for key, value in settings.items(): setattr(n, key, value)
    for key, value in inputs:
        sock = n.inputs[key]
        if isinstance(value, (int, float, tuple)): sock.default_value = value
        else: nt.links.new(value, sock)
    return n

def ramp(nt, fac, interpolation, stops):
    n = node(nt, "ShaderNodeValToRGB", [("Fac", fac)])
    r = n.color_ramp; r.interpolation = interpolation
    r.elements[0].position, r.elements[0].color = stops[0]
    r.elements[1].position, r.elements[1].color = stops[-1]
    for pos, color in stops[1:-1]:
        e = r.elements.new(pos); e.color = color
    return n

def rgb(nt, value):
    n = nt.nodes.new("ShaderNodeRGB"); n.outputs[0].default_value = value
    return n.outputs[0]

def hsv_chain(nt):
    sep = node(nt, "ShaderNodeSeparateColor", [("Color", image(nt))], mode="HSV")
    hue = node(nt, "ShaderNodeMath", [(0, sep.outputs[0]), (1, 0.3)], operation="ADD")
    hue = node(nt, "ShaderNodeMath", [(0, hue.outputs[0])], operation="FRACT")
    val = node(nt, "ShaderNodeMapRange", [("Value", sep.outputs[2]), ("From Max", 1.3), ("To Min", 0.2), ("To Max", 0.9)])
    sat = node(nt, "ShaderNodeClamp", [("Value", sep.outputs[1]), ("Min", 0.2), ("Max", 0.8)])
    comb = node(nt, "ShaderNodeCombineColor", [("Red", hue.outputs[0]), ("Green", sat.outputs[0]), ("Blue", val.outputs[0])], mode="HSV")
    return comb.outputs[0]

group = bpy.data.node_groups.new("Tint", "ShaderNodeTree")
group.interface.new_socket("Color", in_out="INPUT", socket_type="NodeSocketColor")
group.interface.new_socket("Amount", in_out="INPUT", socket_type="NodeSocketFloat")
group.interface.new_socket("Color", in_out="OUTPUT", socket_type="NodeSocketColor")
gi, go = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
inner = mix(group, "OVERLAY", gi.outputs[0], (0.9, 0.2, 0.4), fac=0.5)
group.links.new(gi.outputs[1], by_id(inner.node.inputs, "Factor_Float"))
group.links.new(inner, go.inputs[0])

def grouped(nt):
    g = nt.nodes.new("ShaderNodeGroup"); g.node_tree = group
    nt.links.new(image(nt), g.inputs[0]); g.inputs[1].default_value = 0.6
    return g.outputs[0]

def curves(nt):
    n = node(nt, "ShaderNodeRGBCurve", [("Color", image(nt)), ("Fac", 0.8)])
    n.mapping.curves[3].points.new(0.4, 0.7)
    n.mapping.curves[0].points.new(0.5, 0.2)
    n.mapping.update()
    return n.outputs[0]

def muted(nt):
    n = node(nt, "ShaderNodeInvert", [("Color", image(nt))]); n.mute = True
    return n.outputs[0]

def rerouted(nt):
    r = nt.nodes.new("NodeReroute"); nt.links.new(image(nt), r.inputs[0])
    return node(nt, "ShaderNodeGamma", [("Color", r.outputs[0]), ("Gamma", 0.45)]).outputs[0]

def gamma_zero(nt):  # Cycles: white wherever gamma is 0, the black texel too
    return node(nt, "ShaderNodeGamma", [("Color", image(nt)), ("Gamma", 0.0)]).outputs[0]

def muted_after_reroute(nt):  # the muted link behind the Reroute: the Invert reads its own colour
    r = nt.nodes.new("NodeReroute"); nt.links.new(image(nt), r.inputs[0])
    n = node(nt, "ShaderNodeInvert", [("Fac", 0.6)]); n.inputs["Color"].default_value = (0.2, 0.5, 0.7, 1.0)
    nt.links.new(r.outputs[0], n.inputs["Color"]).is_muted = True
    return n.outputs[0]

def shared(nt):  # each level's two inputs both from the level below: 2^24 paths, one value (the image)
    x = image(nt)
    for _ in range(24):
        x = node(nt, "ShaderNodeMath", [(0, x), (1, x)], operation="ADD").outputs[0]
        x = node(nt, "ShaderNodeMath", [(0, x), (1, 0.5)], operation="MULTIPLY").outputs[0]
    return node(nt, "ShaderNodeCombineColor", [("Red", x), ("Green", 0.5), ("Blue", x)]).outputs[0]

def located(nt):  # a vector into a value socket is the mean of its components (the plane's x / 3)
    info = nt.nodes.new("ShaderNodeObjectInfo")
    v = node(nt, "ShaderNodeMath", [(0, info.outputs["Location"]), (1, 20.0)], operation="ADD")
    return node(nt, "ShaderNodeMath", [(0, v.outputs[0]), (1, 0.02)], operation="MULTIPLY").outputs[0]

def randomised(nt):  # Object Info's Random of an object whose name is not ASCII
    info = nt.nodes.new("ShaderNodeObjectInfo")
    return node(nt, "ShaderNodeCombineColor", [("Red", info.outputs["Random"]), ("Green", 0.3)]).outputs[0]

BLENDS = ["MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD", "OVERLAY", "SOFT_LIGHT",
          "LINEAR_LIGHT", "DIFFERENCE", "EXCLUSION", "SUBTRACT", "DIVIDE", "HUE", "SATURATION", "COLOR", "VALUE"]
chains = {{}}
for i, blend in enumerate(BLENDS):  # the image as A, then as B; a result clamped on every third
    chains["Mix " + blend] = (lambda nt, blend=blend, i=i: mix(nt, blend, image(nt), (0.3, 0.6, 0.9), clamp=i % 3 == 0)
                             if i % 2 == 0 else mix(nt, blend, (0.3, 0.6, 0.0), image(nt), clamp=i % 3 == 0))
chains.update({{
    "MixRGB overlay": lambda nt: mix(nt, "OVERLAY", image(nt), (0.2, 0.7, 0.5), fac=0.5, legacy=True, clamp=True),
    "Hue Saturation": lambda nt: node(nt, "ShaderNodeHueSaturation", [("Color", image(nt)), ("Hue", 0.8),
                                   ("Saturation", 1.4), ("Value", 0.7), ("Fac", 0.9)]).outputs[0],
    "Invert Gamma Contrast": lambda nt: node(nt, "ShaderNodeBrightContrast", [("Color", node(nt, "ShaderNodeGamma", [
        ("Color", node(nt, "ShaderNodeInvert", [("Color", image(nt)), ("Fac", 0.7)]).outputs[0]), ("Gamma", 2.2)]).outputs[0]),
        ("Bright", 0.1), ("Contrast", 0.3)]).outputs[0],
    "Ramp constant": lambda nt: ramp(nt, image(nt), "CONSTANT", [(0.1, (0.1, 0.0, 0.3, 1)), (0.35, (0.9, 0.5, 0.1, 1)),
                                                                 (0.7, (0.2, 0.8, 0.9, 1))]).outputs[0],
    "Ramp ease": lambda nt: ramp(nt, image(nt), "EASE", [(0.2, (1.0, 0.2, 0.1, 1)), (0.8, (0.1, 0.3, 1.0, 1))]).outputs[0],
    "HSV math": hsv_chain,
    "Group": grouped,
    "Curves": curves,
    "Muted": muted,
    "Reroute": rerouted,
    "Constant HSV": lambda nt: node(nt, "ShaderNodeHueSaturation", [("Color", rgb(nt, (0.8, 0.3, 0.1, 1.0))),
                                   ("Hue", 0.6), ("Saturation", 0.7), ("Value", 1.3)]).outputs[0],
    "Gamma zero": gamma_zero,
    "Muted after a Reroute": muted_after_reroute,
    "Shared outputs": shared,
    "Location as a value": located,
    "Random": randomised,
    # Cycles tabulates a ramp at 257 points, i / 256 apart: a Fac just past a stop is the stop's colour.
    "Constant ramp past its stop": lambda nt: ramp(nt, node(nt, "ShaderNodeMath", [(0, 0.2505), (1, 2.0)],
        operation="MULTIPLY").outputs[0], "CONSTANT", [(0.0, (0.1, 0.2, 0.3, 1)), (0.5, (0.9, 0.8, 0.7, 1))]).outputs[0],
    "Constant ramp": lambda nt: ramp(nt, node(nt, "ShaderNodeMath", [(0, 0.3), (1, 0.5)], operation="POWER").outputs[0],
                                     "LINEAR", [(0.0, (0.1, 0.2, 0.9, 1)), (1.0, (0.9, 0.8, 0.1, 1))]).outputs[0],
}})
names = list(chains)
n = len(names)
scene.render.resolution_x = {PIXELS} * n
for i, name in enumerate(names):
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(i + 0.5 - n / 2, 0.0, 0.0))
    bpy.context.object.name = f"Ebene Ä{{i}}"
    bpy.context.object.data.materials.append(chain_material(name, chains[name]))
light_and_camera(scene, n)
result, desc = core_render(scene)
mats = {{m.name: m for m in desc.materials}}
rows = [4 * r + 2 for r in range({TEXELS})]
exported, cycles, celbound, warnings = {{}}, {{}}, {{}}, {{}}
for i, name in enumerate(names):
    m = mats[name]
    warnings[name] = m.warning
    base = np.asarray(m.base_color, dtype=np.float64)
    tex = np.ones(({TEXELS}, {TEXELS}, 3)) if m.texture is None else np.asarray(m.texture)[..., :3]
    exported[name] = (tex * base).tolist()
    cols = [{PIXELS} * i + 4 * c + 2 for c in range({TEXELS})]
    celbound[name] = result.image[np.ix_(rows, cols)][..., :3].tolist()
to_emission()  # Cycles renders each chain's value
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")
for i, name in enumerate(names):
    cols = [{PIXELS} * i + 4 * c + 2 for c in range({TEXELS})]
    cycles[name] = cy[np.ix_(rows, cols)][..., :3].tolist()
out.update(exported=exported, cycles=cycles, celbound=celbound, warnings=warnings, names=names)
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    failures = []
    for name in out["names"]:
        assert out["warnings"][name] is None, out["warnings"][name]
        exported, cycles = np.array(out["exported"][name]), np.array(out["cycles"][name])
        # A surface colour is not negative: the export clamps at 0 what Cycles' emission keeps (Subtract, Linear
        # Light). float32 in both; Cycles' HSV and table look-ups round differently by a few ulp.
        cycles = np.maximum(cycles, 0.0)
        if not np.allclose(exported, cycles, rtol=2e-3, atol=2e-3):
            failures.append(f"{name}: max |export - Cycles| {np.abs(exported - cycles).max():.4f}")
        # Celbound's lit band is the exported colour times one light factor (a sun straight down, 2 bands).
        lit, colour = np.array(out["celbound"][name]), exported
        seen = colour > 0.05
        ratios = lit[seen] / colour[seen]
        if ratios.size and not np.allclose(ratios, np.median(ratios), rtol=2e-2):
            failures.append(
                f"{name}: Celbound's pixels are not the export's colour times one factor: {ratios}"
            )
    assert not failures, "\n".join(failures)


@needs_bpy
def test_alpha_chains_match_cycles(tmp_path):
    """The alpha evaluated as the colour is: an image's Alpha through Math nodes into the BSDF's Alpha, a Mix
    Shader with a Transparent BSDF whose factor is an image's alpha or a test on its colour, and a constant
    chain. Cycles renders them over a transparent film: its alpha is 1 − what the surface lets through, which
    the export's alpha times its texture's alpha must give. Cycles picks transparency by sample, so its alpha
    is the mean of 4,096 samples over each texel's 2 x 2 middle pixels (standard deviation at most 0.004):
    0.02 apart fails."""
    out = run_bpy(
        f"""
scene = new_scene({PIXELS}, {PIXELS})
rng = np.random.default_rng(11)
px = rng.uniform(0.0, 1.0, ({TEXELS}, {TEXELS}, 4)).astype(np.float32)
px[0, 0, 3], px[0, 1, 3] = 0.0, 1.0
img = bpy.data.images.new("Texels", {TEXELS}, {TEXELS}, alpha=True, float_buffer=True)
img.pixels.foreach_set(px[::-1].ravel())

def image(nt, output="Alpha"):
    tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
    return tex.outputs[output]

def math(nt, operation, a, b):
    n = nt.nodes.new("ShaderNodeMath"); n.operation = operation
    for sock, v in zip(n.inputs, (a, b)):
        if isinstance(v, float): sock.default_value = v
        else: nt.links.new(v, sock)
    return n.outputs[0]

def through_mix_shader(nt, bsdf, out, fac, transparent_first):
    mix = nt.nodes.new("ShaderNodeMixShader"); clear = nt.nodes.new("ShaderNodeBsdfTransparent")
    nt.links.new(fac, mix.inputs[0])
    nt.links.new(clear.outputs[0], mix.inputs[1 if transparent_first else 2])
    nt.links.new(bsdf.outputs[0], mix.inputs[2 if transparent_first else 1])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])

cases = {{
    "Alpha times half": lambda nt, bsdf, out: nt.links.new(math(nt, "MULTIPLY", image(nt), 0.5), bsdf.inputs["Alpha"]),
    "Mix Shader by alpha": lambda nt, bsdf, out: through_mix_shader(nt, bsdf, out, image(nt), True),
    "Mix Shader by colour": lambda nt, bsdf, out: through_mix_shader(
        nt, bsdf, out, math(nt, "LESS_THAN", image(nt, "Color"), 0.5), False),
    "Both": lambda nt, bsdf, out: (nt.links.new(math(nt, "POWER", image(nt), 0.5), bsdf.inputs["Alpha"]),
                                   through_mix_shader(nt, bsdf, out, math(nt, "MULTIPLY", image(nt), 0.8), True)),
    "Constant": lambda nt, bsdf, out: nt.links.new(math(nt, "POWER", 0.6, 2.0), bsdf.inputs["Alpha"]),
}}
names = list(cases)
n = len(names)
scene.render.resolution_x = {PIXELS} * n
scene.render.film_transparent = True
for i, name in enumerate(names):
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(i + 0.5 - n / 2, 0.0, 0.0))
    m = bpy.data.materials.new(name); m.use_nodes = True
    nt = m.node_tree
    bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
    cases[name](nt, bsdf, next(x for x in nt.nodes if x.type == "OUTPUT_MATERIAL"))
    if hasattr(m, "surface_render_method"): m.surface_render_method = "BLENDED"
    else: m.blend_method = "BLEND"
    bpy.context.object.data.materials.append(m)
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=float(n))
desc, *_ = export(scene)
mats = {{m.name: m for m in desc.materials}}
exported, cycles, warnings = {{}}, {{}}, {{}}
for name in names:
    m = mats[name]
    warnings[name] = m.warning
    tex = np.ones(({TEXELS}, {TEXELS})) if m.texture is None else np.asarray(m.texture)[..., 3]
    exported[name] = (m.alpha * tex).tolist()
render_cycles_reference(scene, "cycles.exr", samples=1024)
cy = read_image("cycles.exr")[..., 3]
middles = cy.reshape({TEXELS}, 4, n * {TEXELS}, 4)[:, 1:3, :, 1:3].mean(axis=(1, 3))  # texel rows, texel columns
for i, name in enumerate(names):
    cycles[name] = middles[:, {TEXELS} * i : {TEXELS} * (i + 1)].tolist()
out.update(exported=exported, cycles=cycles, warnings=warnings, names=names)
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    for name in out["names"]:
        assert out["warnings"][name] is None, out["warnings"][name]
        exported, cycles = np.array(out["exported"][name]), np.array(out["cycles"][name])
        assert np.allclose(exported, cycles, atol=0.02), (name, exported.round(3), cycles.round(3))


@needs_bpy
def test_constant_chains_set_emission_world_and_light_colours(tmp_path):
    """A material's Emission, the world's Background and a light's Emission node fed by constant chains (RGB,
    Value, Math, Mix nodes) take the chains' values, as Cycles does, with nothing in the report; a chain over
    a texture still counts by the socket's own value and says so (the world)."""
    out = run_bpy(
        """
scene = new_scene(32, 32)
def rgb(nt, value):
    n = nt.nodes.new("ShaderNodeRGB"); n.outputs[0].default_value = (*value, 1.0)
    return n.outputs[0]
def times(nt, a, b):
    n = nt.nodes.new("ShaderNodeMath"); n.operation = "MULTIPLY"; n.inputs[0].default_value = a
    n.inputs[1].default_value = b
    return n.outputs[0]
m = bpy.data.materials.new("Glow"); m.use_nodes = True; nt = m.node_tree
bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
ins, mixed = rgba_mix(nt)
ins["Factor_Float"].default_value = 0.25
nt.links.new(rgb(nt, (1.0, 0.0, 0.0)), ins["A_Color"]); nt.links.new(rgb(nt, (0.0, 0.0, 1.0)), ins["B_Color"])
nt.links.new(mixed, bsdf.inputs["Emission Color"])
nt.links.new(times(nt, 2.0, 1.5), bsdf.inputs["Emission Strength"])
bpy.ops.mesh.primitive_plane_add(size=1.0); bpy.context.object.data.materials.append(m)
if scene.world.node_tree is None:  # up to 4.5 a new world uses no nodes
    scene.world.use_nodes = True
wt = scene.world.node_tree
bg = next(x for x in wt.nodes if x.type == "BACKGROUND")
wt.links.new(rgb(wt, (0.1, 0.2, 0.3)), bg.inputs["Color"]); wt.links.new(times(wt, 0.5, 0.8), bg.inputs["Strength"])
light = bpy.data.lights.new("Lamp", "POINT"); light.energy = 10.0; light.color = (1.0, 0.5, 1.0)
light.use_nodes = True
lt = light.node_tree
emission = next(x for x in lt.nodes if x.type == "EMISSION")
lt.links.new(rgb(lt, (0.5, 1.0, 0.25)), emission.inputs["Color"]); lt.links.new(times(lt, 3.0, 1.0), emission.inputs["Strength"])
scene.collection.objects.link(bpy.data.objects.new("Lamp", light))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=2.0)
desc, *_ = export(scene)
glow = next(x for x in desc.materials if x.name == "Glow")
out["emission"] = [list(glow.emission_color), glow.emission_strength, glow.warning]
out["world"] = [list(desc.world.color), desc.world.strength, desc.world.warning]
out["light"] = [list(desc.lights[0].color), desc.lights[0].energy]
light.node_tree.links.remove(emission.inputs["Strength"].links[0])
emission.inputs["Strength"].default_value = 1.0
lt.links.remove(emission.inputs["Color"].links[0])
desc, *_ = export(scene)
out["light_plain"] = [list(desc.lights[0].color), desc.lights[0].energy]
tex = wt.nodes.new("ShaderNodeTexNoise"); wt.links.new(tex.outputs["Color"], bg.inputs["Color"])
desc, *_ = export(scene)
out["world_noise"] = [list(desc.world.color), desc.world.strength, desc.world.warning]
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    color, strength, warning = out["emission"]
    assert warning is None
    np.testing.assert_allclose(np.array(color) * strength, np.array([0.75, 0.0, 0.25]) * 3.0, rtol=1e-5)
    color, strength, warning = out["world"]
    assert warning is None
    np.testing.assert_allclose(color, [0.1, 0.2, 0.3], rtol=1e-5)
    assert abs(strength - 0.4) < 1e-6
    (color, energy), (plain_color, plain_energy) = out["light"], out["light_plain"]
    np.testing.assert_allclose(np.array(color) / np.array(plain_color), [0.5, 1.0, 0.25], rtol=1e-5)
    assert abs(energy / plain_energy - 3.0) < 1e-5
    color, strength, warning = out["world_noise"]
    assert "Noise" in warning and abs(strength - 0.4) < 1e-6, warning


@needs_bpy
def test_colour_attribute_chains_match_cycles(tmp_path):
    """A Color Attribute put through colour nodes: its corner colours go through the chain (the mesh's
    colours), as Cycles evaluates the chain on them. Each plane is 4 x 4 faces of one colour each (every
    corner of a face alike, so interpolation cannot tell before from after); Cycles' emission at each face's
    centre against the exported corner colours there, and Celbound's lit pixels against them."""
    out = run_bpy(
        f"""
{CHAIN_SCENE}
scene = new_scene({PIXELS}, {PIXELS})
rng = np.random.default_rng(5)
face_colors = rng.uniform(0.0, 1.0, ({TEXELS} * {TEXELS}, 3)).astype(np.float32)
face_colors[0], face_colors[1] = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)

def grid_mesh(name):
    verts, faces = [], []
    for r in range({TEXELS}):  # row 0 at the top (+y), as the image rows
        for c in range({TEXELS}):
            x0, y1 = c / {TEXELS} - 0.5, 0.5 - r / {TEXELS}
            k = len(verts)
            verts += [(x0, y1 - 0.25, 0), (x0 + 0.25, y1 - 0.25, 0), (x0 + 0.25, y1, 0), (x0, y1, 0)]
            faces.append((k, k + 1, k + 2, k + 3))
    me = bpy.data.meshes.new(name); me.from_pydata(verts, [], faces); me.update()
    attr = me.color_attributes.new("Paint", "FLOAT_COLOR", "CORNER")
    rgba = np.ones((len(me.loops), 4), np.float32); rgba[:, :3] = np.repeat(face_colors, 4, axis=0)
    attr.data.foreach_set("color", rgba.ravel())
    return me

def paint(nt):
    n = nt.nodes.new("ShaderNodeVertexColor"); n.layer_name = "Paint"
    return n.outputs["Color"]

def mix(nt, blend, fac, color):
    ins, result = rgba_mix(nt, blend)
    ins["Factor_Float"].default_value = fac; ins["B_Color"].default_value = (*color, 1.0)
    nt.links.new(paint(nt), ins["A_Color"])
    return result

def hue(nt):
    n = nt.nodes.new("ShaderNodeHueSaturation"); n.inputs["Hue"].default_value = 0.3
    n.inputs["Saturation"].default_value = 1.5; nt.links.new(paint(nt), n.inputs["Color"])
    return n.outputs[0]

def ramp(nt):
    n = nt.nodes.new("ShaderNodeValToRGB"); n.color_ramp.interpolation = "CONSTANT"
    n.color_ramp.elements[1].position = 0.4; n.color_ramp.elements[1].color = (0.9, 0.6, 0.1, 1.0)
    nt.links.new(paint(nt), n.inputs["Fac"])
    return n.outputs["Color"]

chains = {{
    "Multiply half": lambda nt: mix(nt, "MULTIPLY", 0.5, (0.2, 0.5, 1.0)),
    "Overlay": lambda nt: mix(nt, "OVERLAY", 0.8, (0.9, 0.3, 0.2)),
    "Hue": hue,
    "Ramp": ramp,
}}
names = list(chains)
n = len(names)
scene.render.resolution_x = {PIXELS} * n
for i, name in enumerate(names):
    ob = bpy.data.objects.new(name, grid_mesh(name)); scene.collection.objects.link(ob)
    ob.location = (i + 0.5 - n / 2, 0.0, 0.0)
    ob.data.materials.append(chain_material(name, chains[name]))
light_and_camera(scene, n)
desc, core_scene, settings, frame = export(scene)
import celbound
result = celbound.render(core_scene, settings)
rows = [4 * r + 2 for r in range({TEXELS})]
exported, cycles, celbound_px, warnings = {{}}, {{}}, {{}}, {{}}
for i, name in enumerate(names):
    warnings[name] = next(m for m in desc.materials if m.name == name).warning
    inst = next(x for x in desc.instances if x.name == name)
    colors = np.asarray(desc.meshes[inst.mesh].colors)
    exported[name] = colors[::4].reshape({TEXELS}, {TEXELS}, 3).tolist()  # each face's first corner
    cols = [{PIXELS} * i + 4 * c + 2 for c in range({TEXELS})]
    celbound_px[name] = result.image[np.ix_(rows, cols)][..., :3].tolist()
to_emission()
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")
for i, name in enumerate(names):
    cycles[name] = cy[np.ix_(rows, [{PIXELS} * i + 4 * c + 2 for c in range({TEXELS})])][..., :3].tolist()
out.update(exported=exported, cycles=cycles, celbound=celbound_px, warnings=warnings, names=names)
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    for name in out["names"]:
        assert out["warnings"][name] is None, out["warnings"][name]
        exported, cycles = np.array(out["exported"][name]), np.array(out["cycles"][name])
        assert np.allclose(exported, np.maximum(cycles, 0.0), rtol=2e-3, atol=2e-3), (name, exported, cycles)
        lit, seen = np.array(out["celbound"][name]), exported > 0.05
        ratios = lit[seen] / exported[seen]
        assert np.allclose(ratios, np.median(ratios), rtol=2e-2), (name, ratios)


@needs_bpy
def test_an_emissive_map_glows_per_texel_as_in_cycles(tmp_path):
    """A glTF-style emissive map: an Image Texture, times a colour in a Multiply mix, into the Principled
    BSDF's Emission Color at Strength 2, the Base Color another image. The export's emission texture times
    its emission colour and strength is Cycles' emission of the same chain at each texel's centre, and
    Celbound's pixels are those of the material without emission plus that glow."""
    out = run_bpy(
        f"""
scene = new_scene({PIXELS}, {PIXELS})
rng = np.random.default_rng(3)
def image(name, px):
    img = bpy.data.images.new(name, {TEXELS}, {TEXELS}, float_buffer=True)
    img.pixels.foreach_set(px[::-1].ravel())
    return img
glow_px = np.ones(({TEXELS}, {TEXELS}, 4), np.float32)
glow_px[..., :3] = rng.uniform(0.0, 1.0, ({TEXELS}, {TEXELS}, 3)) * (rng.uniform(size=({TEXELS}, {TEXELS}, 1)) > 0.5)
base_px = np.ones(({TEXELS}, {TEXELS}, 4), np.float32); base_px[..., :3] = rng.uniform(0.2, 0.9, ({TEXELS}, {TEXELS}, 3))
glow_img, base_img = image("Glow", glow_px), image("Base", base_px)
m = bpy.data.materials.new("Emissive"); m.use_nodes = True; nt = m.node_tree
bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
bsdf.inputs["Roughness"].default_value = 1.0; bsdf.inputs["Specular IOR Level"].default_value = 0.0
def tex(img):
    t = nt.nodes.new("ShaderNodeTexImage"); t.image = img; t.interpolation = "Closest"
    return t.outputs["Color"]
nt.links.new(tex(base_img), bsdf.inputs["Base Color"])
ins, result_socket = rgba_mix(nt, "MULTIPLY")
ins["Factor_Float"].default_value = 1.0; ins["B_Color"].default_value = (1.0, 0.8, 0.5, 1.0)
nt.links.new(tex(glow_img), ins["A_Color"])
nt.links.new(result_socket, bsdf.inputs["Emission Color"])
bsdf.inputs["Emission Strength"].default_value = 2.0
bpy.ops.mesh.primitive_plane_add(size=1.0); bpy.context.object.data.materials.append(m)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 2.0; light.angle = 0.0
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=1.0)
scene.celbound.bands = 2; scene.celbound.bounces = 0; scene.celbound.outline = False
rows = [4 * r + 2 for r in range({TEXELS})]
result, desc = core_render(scene)
mat = desc.materials[0]
out["warning"] = mat.warning
out["exported"] = (np.asarray(mat.emission_texture) * np.asarray(mat.emission_color) * mat.emission_strength).tolist()
out["lit"] = result.image[np.ix_(rows, rows)][..., :3].tolist()
bsdf.inputs["Emission Strength"].default_value = 0.0
dark, desc = core_render(scene)
out["dark"] = dark.image[np.ix_(rows, rows)][..., :3].tolist()
out["dark_emission"] = [desc.materials[0].emission_strength, desc.materials[0].emission_texture is None]
emission = nt.nodes.new("ShaderNodeEmission"); emission.inputs["Strength"].default_value = 2.0
nt.links.new(result_socket, emission.inputs["Color"])
nt.links.new(emission.outputs[0], next(x for x in nt.nodes if x.type == "OUTPUT_MATERIAL").inputs["Surface"])
bpy.data.objects["Sun"].hide_render = True
render_cycles_reference(scene, "cycles.exr")
out["cycles"] = read_image("cycles.exr")[np.ix_(rows, rows)][..., :3].tolist()
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    assert out["warning"] is None, out["warning"]
    exported, cycles = np.array(out["exported"]), np.array(out["cycles"])
    assert (
        cycles.max() > 0.5 and (cycles.max(axis=-1) == 0.0).any()
    )  # texels that glow and texels that do not
    np.testing.assert_allclose(exported, cycles, rtol=2e-3, atol=2e-3)
    assert out["dark_emission"] == [0.0, True]
    np.testing.assert_allclose(np.array(out["lit"]) - np.array(out["dark"]), exported, atol=1e-5)


@needs_bpy
def test_mixed_diffuse_bsdfs_take_the_mixed_albedo_as_cycles_shades_it(tmp_path):
    """Two or more Diffuse BSDFs mixed (by a constant, by a mask image, through an Add Shader, with a
    Glossy BSDF beside them) shade as one Lambertian BSDF of the mixed albedo. Cycles renders them lit by a
    sun straight down (direct light only): π / E times its pixel at each texel's centre is the albedo there,
    which the export must give (within 1%: the Glossy's own share is not Celbound's, so that plane is
    compared on its diffuse part, rendered without the Glossy)."""
    out = run_bpy(
        f"""
scene = new_scene({PIXELS}, {PIXELS})
rng = np.random.default_rng(9)
mask = np.ones(({TEXELS}, {TEXELS}, 4), np.float32)
mask[..., :3] = rng.uniform(0.0, 1.0, ({TEXELS}, {TEXELS}, 1))
mask[0, 0, :3], mask[0, 1, :3] = 0.0, 1.0
img = bpy.data.images.new("Mask", {TEXELS}, {TEXELS}, float_buffer=True)
img.pixels.foreach_set(mask[::-1].ravel())

def diffuse(nt, color):
    d = nt.nodes.new("ShaderNodeBsdfDiffuse"); d.inputs["Roughness"].default_value = 0.0
    d.inputs["Color"].default_value = (*color, 1.0)
    return d.outputs[0]

def shader(nt, kind, fac, a, b):
    n = nt.nodes.new(kind)
    if fac is not None:
        if isinstance(fac, float): n.inputs[0].default_value = fac
        else: nt.links.new(fac, n.inputs[0])
    nt.links.new(a, n.inputs[-2]); nt.links.new(b, n.inputs[-1])
    return n.outputs[0]

def masked(nt):
    t = nt.nodes.new("ShaderNodeTexImage"); t.image = img; t.interpolation = "Closest"
    return t.outputs["Color"]

RED, BLUE, GREEN = (0.8, 0.1, 0.1), (0.1, 0.2, 0.9), (0.1, 0.5, 0.1)
cases = {{
    "Constant": lambda nt, glossy: shader(nt, "ShaderNodeMixShader", 0.25, diffuse(nt, RED), diffuse(nt, BLUE)),
    "Mask": lambda nt, glossy: shader(nt, "ShaderNodeMixShader", masked(nt), diffuse(nt, RED), diffuse(nt, BLUE)),
    "Add": lambda nt, glossy: shader(nt, "ShaderNodeAddShader", None, diffuse(nt, RED), diffuse(nt, GREEN)),
    "With glossy": lambda nt, glossy: shader(
        nt, "ShaderNodeMixShader", 0.3,
        shader(nt, "ShaderNodeMixShader", masked(nt), diffuse(nt, RED), diffuse(nt, GREEN)),
        nt.nodes.new("ShaderNodeBsdfGlossy").outputs[0] if glossy else diffuse(nt, (0.0, 0.0, 0.0))),
}}
names = list(cases)
n = len(names)
scene.render.resolution_x = {PIXELS} * n
for i, name in enumerate(names):
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(i + 0.5 - n / 2, 0.0, 0.0))
    m = bpy.data.materials.new(name); m.use_nodes = True; nt = m.node_tree
    for x in [x for x in nt.nodes if x.type != "OUTPUT_MATERIAL"]: nt.nodes.remove(x)
    nt.links.new(cases[name](nt, True), next(x for x in nt.nodes if x.type == "OUTPUT_MATERIAL").inputs["Surface"])
    bpy.context.object.data.materials.append(m)
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 2.0; light.angle = 0.0
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=float(n))
desc, *_ = export(scene)
rows = [4 * r + 2 for r in range({TEXELS})]
exported, warnings = {{}}, {{}}
for name in names:
    m = next(x for x in desc.materials if x.name == name)
    tex = np.ones(({TEXELS}, {TEXELS}, 3)) if m.texture is None else np.asarray(m.texture)[..., :3]
    exported[name] = (tex * np.asarray(m.base_color)).tolist()
    warnings[name] = m.warning
m = bpy.data.materials["With glossy"]; nt = m.node_tree  # its diffuse part alone (a black diffuse for the glossy)
for x in [x for x in nt.nodes if x.type != "OUTPUT_MATERIAL"]: nt.nodes.remove(x)
nt.links.new(cases["With glossy"](nt, False), next(x for x in nt.nodes if x.type == "OUTPUT_MATERIAL").inputs["Surface"])
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")[..., :3] * (np.pi / 2.0)
out.update(exported=exported, warnings=warnings, names=names, cycles={{
    name: cy[np.ix_(rows, [{PIXELS} * i + 4 * c + 2 for c in range({TEXELS})])].tolist() for i, name in enumerate(names)}})
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    for name in out["names"]:
        assert out["warnings"][name] is None, out["warnings"][name]
        exported, cycles = np.array(out["exported"][name]), np.array(out["cycles"][name])
        if name == "With glossy":  # the diffuse part is 0.7 of the surface: Celbound's albedo is undimmed
            cycles = cycles / 0.7
        np.testing.assert_allclose(exported, cycles, rtol=1e-2, atol=2e-3, err_msg=name)


@needs_bpy
def test_use_texture_off_sees_a_white_image_through_the_chain(tmp_path):
    """The material panel's Use Texture off: no texture, and the colour nodes after the image see white
    (a Mix of 0.3 towards a colour gives 0.7 white plus 0.3 of it), not the socket's own colour."""
    out = run_bpy(
        """
scene = new_scene(16, 16)
img = bpy.data.images.new("Any", 2, 2)
m = bpy.data.materials.new("Tinted"); m.use_nodes = True; nt = m.node_tree
bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img
ins, mixed = rgba_mix(nt)
ins["Factor_Float"].default_value = 0.3; ins["B_Color"].default_value = (0.2, 0.4, 0.0, 1.0)
nt.links.new(tex.outputs["Color"], ins["A_Color"])
nt.links.new(mixed, bsdf.inputs["Base Color"])
m.celbound.use_texture = False
bpy.ops.mesh.primitive_plane_add(); bpy.context.object.data.materials.append(m)
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=2.0)
desc, *_ = export(scene)
out["base"], out["texture"] = list(desc.materials[0].base_color), desc.materials[0].texture is None
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    assert out["texture"]
    np.testing.assert_allclose(out["base"], [0.76, 0.82, 0.7], rtol=1e-5)


@needs_bpy
def test_object_info_gives_each_object_its_own_colour_as_in_cycles(tmp_path):
    """One material on six planes and two collection instances of a seventh, its Base Color from an Object
    Info node: the object's colour mixed with its Random number (a hash of the object's name, or the
    instance's random id) through a Color Ramp, and its pass index through Math. It is exported once per
    object (eight materials), and each plane's colour is Cycles' emission of the same chain there; a
    material that reads no Object Info stays one, and one that reads only the pass index is one per index."""
    out = run_bpy(
        """
scene = new_scene(8 * 8, 8)
m = bpy.data.materials.new("Scatter"); m.use_nodes = True; nt = m.node_tree
bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
info = nt.nodes.new("ShaderNodeObjectInfo")
ramp = nt.nodes.new("ShaderNodeValToRGB")
ramp.color_ramp.elements[0].color = (0.9, 0.1, 0.1, 1.0); ramp.color_ramp.elements[1].color = (0.1, 0.2, 0.9, 1.0)
nt.links.new(info.outputs["Random"], ramp.inputs["Fac"])
index = nt.nodes.new("ShaderNodeMath"); index.operation = "MULTIPLY"; index.inputs[1].default_value = 0.1
nt.links.new(info.outputs["Object Index"], index.inputs[0])
ins, result = rgba_mix(nt, "MULTIPLY")
nt.links.new(index.outputs[0], ins["Factor_Float"])
nt.links.new(ramp.outputs["Color"], ins["A_Color"]); nt.links.new(info.outputs["Color"], ins["B_Color"])
nt.links.new(result, bsdf.inputs["Base Color"])
emission = nt.nodes.new("ShaderNodeEmission"); nt.links.new(result, emission.inputs["Color"])
plain = bpy.data.materials.new("Plain")
rng = np.random.default_rng(2)
for i in range(6):
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(i + 0.5 - 4.0, 0.0, 0.0))
    ob = bpy.context.object; ob.name = f"Pebble.{i:03d}"
    ob.color = (*rng.uniform(0.2, 1.0, 3), 1.0); ob.pass_index = i * 2
    ob.data.materials.append(m if i < 5 else plain)
    if i == 5: ob.material_slots[0].link = "OBJECT"; ob.material_slots[0].material = m
bpy.ops.mesh.primitive_plane_add(size=0.2, location=(0.0, 0.0, -1.0)); bpy.context.object.data.materials.append(plain)
rocks = bpy.data.collections.new("Rocks")
rock = bpy.data.objects.new("Rock", bpy.data.meshes.new("Rock"))
bpy.ops.mesh.primitive_plane_add(size=1.0); src = bpy.context.object
rock.data = src.data.copy(); rock.data.materials.clear(); rock.data.materials.append(m)
bpy.data.objects.remove(src); rocks.objects.link(rock)
for i, x in enumerate((2.5, 3.5)):
    empty = bpy.data.objects.new(f"RockInstance.{i}", None); scene.collection.objects.link(empty)
    empty.instance_type = "COLLECTION"; empty.instance_collection = rocks; empty.location = (x, 0.0, 0.0)
by_index = bpy.data.materials.new("ByIndex"); by_index.use_nodes = True; bt = by_index.node_tree
grey = bt.nodes.new("ShaderNodeMath"); grey.operation = "MULTIPLY"; grey.inputs[1].default_value = 0.2
bt.links.new(bt.nodes.new("ShaderNodeObjectInfo").outputs["Object Index"], grey.inputs[0])
bt.links.new(grey.outputs[0], next(x for x in bt.nodes if x.type == "BSDF_PRINCIPLED").inputs["Base Color"])
for i, index in enumerate((1, 1, 2)):  # out of view; the first two differ only in what it does not read
    bpy.ops.mesh.primitive_plane_add(size=0.2, location=(i, 0.0, -1.0)); ob = bpy.context.object
    ob.pass_index = index; ob.color = (0.1 * i, 0.5, 0.5, 1.0); ob.data.materials.append(by_index)
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=8.0)
desc, *_ = export(scene)
by_name = {inst.name: desc.materials[inst.materials[0]] for inst in desc.instances}
out["names"] = [f"Pebble.{i:03d}" for i in range(6)] + [f"RockInstance.{i}/Rock" for i in range(2)]
out["exported"] = [list(by_name[n].base_color) for n in out["names"]]
out["materials"] = sorted(x.name for x in desc.materials)
out["warnings"] = [x.warning for x in desc.materials]
nt.links.new(emission.outputs[0], next(x for x in nt.nodes if x.type == "OUTPUT_MATERIAL").inputs["Surface"])
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")
out["cycles"] = [cy[4, 8 * i + 4, :3].tolist() for i in range(8)]
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    # ByIndex reads only the pass index: objects that differ in nothing else share one export.
    assert out["materials"] == ["ByIndex"] * 2 + ["Plain"] + ["Scatter"] * 8, out["materials"]
    assert not any(out["warnings"]), out["warnings"]
    exported, cycles = np.array(out["exported"]), np.array(out["cycles"])
    assert np.ptp(exported, axis=0).max() > 0.1  # the objects differ
    np.testing.assert_allclose(exported, cycles, rtol=2e-3, atol=2e-3)


@needs_bpy
def test_a_textured_material_reading_object_info_stays_one_material_and_says_so(tmp_path):
    """Object Info mixed with an image on 50 objects, and beside a normal map in a second slot: per-object
    exports would each hold (and the core copy) the image's pixels, so each material is exported once, with
    the defaults, and the report says so."""
    out = run_bpy(
        """
scene = new_scene(16, 16)
img = bpy.data.images.new("Rock", 64, 64)
m = bpy.data.materials.new("Rocks"); m.use_nodes = True; nt = m.node_tree
bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img
info = nt.nodes.new("ShaderNodeObjectInfo")
ins, mixed = rgba_mix(nt, "MULTIPLY")
nt.links.new(tex.outputs["Color"], ins["A_Color"]); nt.links.new(info.outputs["Color"], ins["B_Color"])
nt.links.new(mixed, bsdf.inputs["Base Color"])
bumped = bpy.data.materials.new("Bumped"); bumped.use_nodes = True; bt = bumped.node_tree
bt.links.new(bt.nodes.new("ShaderNodeObjectInfo").outputs["Color"], bt.nodes["Principled BSDF"].inputs["Base Color"])
nmap = bt.nodes.new("ShaderNodeNormalMap"); bump_tex = bt.nodes.new("ShaderNodeTexImage"); bump_tex.image = img
bt.links.new(bump_tex.outputs["Color"], nmap.inputs["Color"]); bt.links.new(nmap.outputs["Normal"], bt.nodes["Principled BSDF"].inputs["Normal"])
bpy.ops.mesh.primitive_plane_add(size=0.1); src = bpy.context.object; src.data.materials.append(m)
src.data.materials.append(bumped)
for i in range(49):
    o = src.copy(); scene.collection.objects.link(o); o.location = (i * 0.1, 0.0, 0.0); o.color = (i / 49, 0.5, 0.5, 1.0)
add_camera(scene)
desc, *_ = export(scene)
out["materials"] = len(desc.materials)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    assert out["materials"] == 2  # Rocks and Bumped (its normal map's pixels count as a texture's)
    assert sum("Object Info" in w and "not exported per object" in w for w in out["warnings"]) == 2, out[
        "warnings"
    ]
