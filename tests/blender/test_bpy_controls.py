"""The artist controls in Blender 4.5 (the bpy wheel): each one is registered, drawn in its panel, exported,
and changes the render where it should and only there. Renders go through the CELBOUND engine at small sizes
and are compared through the render result's pixels (EXR, linear), several controls per process."""

from __future__ import annotations

import pytest

from .conftest import needs_bpy, run_bpy

pytestmark = needs_bpy

# A ball on a ground plane under a sun from the right and front (its shadow falls to the left and behind),
# seen from the front; no bounce, a dim grey world (ambient 0.1). The core gives instances ids in name
# order: Ball 0, Ground 1.
BALL_SCENE = """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, -6.0, 3.0), target=(-0.6, 0.0, 0.8))
ground_mat = principled_material("GroundMat", (0.6, 0.6, 0.6))
ball_mat = principled_material("BallMat", (0.8, 0.3, 0.2))
bpy.ops.mesh.primitive_plane_add(size=12.0)
ground = bpy.context.object
ground.name = "Ground"
ground.data.materials.append(ground_mat)
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0.0, 0.0, 1.1))
ball = bpy.context.object
ball.name = "Ball"
ball.data.materials.append(ball_mat)
for p in ball.data.polygons:
    p.use_smooth = True
bpy.ops.object.light_add(type="SUN", rotation=(0.5, 0.8, 0.0))
sun = bpy.context.object
sun.data.energy = 3.0
set_world_color(scene, (0.1, 0.1, 0.1))
cb = scene.celbound
cb.bounces = 0
BALL, GROUND = 0, 1

def render(name):
    render_exr(scene, name + ".exr")
    return read_image(name + ".exr")[..., :3].astype(np.float64)

def core_passes():
    res, desc = core_render(scene)
    assert [i.name for i in desc.instances] == ["Ball", "Ground"]
    return res.passes["object"], res.passes["outline"] > 0

def changed(a, b):
    return np.abs(a - b).max(axis=-1) > 0

def is_color(img, color):
    return np.abs(img - np.asarray(color, dtype=np.float64)).max(axis=-1) < 1e-6
"""


def test_controls_registered_drawn_and_passes_listed(tmp_path):
    out = run_bpy(
        BALL_SCENE
        + """
from celbound_blender import ui
from panel_stub import drawn as drawn_in

def drawn(panel, **context):
    return drawn_in(panel, engine="CELBOUND", scene=scene, view_layer=scene.view_layers[0], **context)

ball_mat.celbound.band_mode = "COUNT"
out["material"] = {
    p.__name__: drawn(p, material=ball_mat)
    for p in (ui.MATERIAL_PT_celbound, ui.MATERIAL_PT_celbound_specular, ui.MATERIAL_PT_celbound_rim,
              ui.MATERIAL_PT_celbound_hull, ui.MATERIAL_PT_celbound_emission)
}
out["object"] = drawn(ui.OBJECT_PT_celbound, object=ball)
out["object_on_light"] = drawn(ui.OBJECT_PT_celbound, object=sun)
lights = {}
for kind in ("SUN", "POINT", "SPOT", "AREA"):
    sun.data.type = kind
    lights[kind] = drawn(ui.DATA_PT_celbound_light, light=sun.data)
sun.data.type = "SUN"
out["light"] = lights
out["no_light"] = drawn(ui.DATA_PT_celbound_light, light=None)
out["render"] = {
    p.__name__: drawn(p)
    for p in (ui.RENDER_PT_celbound_shading, ui.RENDER_PT_celbound_outline,
              ui.RENDER_PT_celbound_outline_falloff, ui.RENDER_PT_celbound_hull,
              ui.RENDER_PT_celbound_antialias, ui.RENDER_PT_celbound_pruning)
}
out["view_layer"] = drawn(ui.VIEWLAYER_PT_celbound_passes)
cb.per_light_bands = True
out["pruning_suspended_panel"] = drawn(ui.RENDER_PT_celbound_pruning)
cb.per_light_bands = False
out["registered"] = [c.__name__ for c in ui._CLASSES if c.is_registered]

def describe(group, name):
    p = group.bl_rna.properties[name]
    return {"description": p.description, "subtype": p.subtype, "default": getattr(p, "default", None)}

out["props"] = {
    "material": {n: describe(ball_mat.celbound, n) for n in (
        "softness", "use_specular", "specular_size", "specular_threshold", "specular_color", "use_rim",
        "rim_width", "rim_color", "rim_facing_light", "emission_color", "emission_strength",
        "receives_shadows", "hull")},
    "scene": {n: describe(cb, n) for n in ("per_light_bands", "pruning", "outline_silhouette",
                                            "outline_width_unit", "outline_reference_height")},
    "view_layer": {"use_pass_lighting": describe(scene.view_layers[0].celbound, "use_pass_lighting")},
    "object": {n: describe(ball.celbound, n) for n in ("outline", "outline_width", "use_outline_color")},
}
out["defaults"] = {
    "reference_height": cb.outline_reference_height, "unit": cb.outline_width_unit,
    "silhouette": cb.outline_silhouette, "visible_shadow": ball.visible_shadow,
    "use_shadow": sun.data.use_shadow, "lighting": scene.view_layers[0].celbound.use_pass_lighting,
}

# The passes as the compositor sees them: a Render Layers node lists what update_render_passes registers.
_, layers, _ = compositor(scene)
outputs = lambda: [o.name for o in layers.outputs if o.enabled]
out["outputs"] = outputs()
scene.view_layers[0].celbound.use_pass_lighting = True
out["outputs_lighting"] = outputs()
scene.view_layers[0].celbound.use_pass_lighting = False
cb.per_light_bands = True
out["outputs_per_light"] = outputs()
cb.per_light_bands = False
cb.pruning = "OFF"
out["outputs_off"] = outputs()

celbound_blender.unregister()
out["after"] = [hasattr(bpy.types.Object, "celbound"), hasattr(bpy.types.ViewLayer, "celbound")]
""",
        tmp_path,
    )
    mat = out["material"]
    assert {"softness", "receives_shadows", "bands"} <= set(mat["MATERIAL_PT_celbound"])
    assert mat["MATERIAL_PT_celbound_specular"] == [
        "use_specular",
        "specular_size",
        "specular_threshold",
        "specular_color",
    ]
    assert mat["MATERIAL_PT_celbound_rim"] == ["use_rim", "rim_width", "rim_color", "rim_facing_light"]
    assert mat["MATERIAL_PT_celbound_emission"] == ["emission_color", "emission_strength"]
    assert mat["MATERIAL_PT_celbound_hull"] == ["hull", "hull_width_unit", "hull_width", "hull_color"]
    assert out["object"] == [
        "visible_camera",
        "visible_shadow",
        "outline",
        "outline_width",
        "use_outline_color",
        "outline_color",
    ]
    assert out["object_on_light"] is None and out["no_light"] is None
    for kind, props in out["light"].items():
        assert {"color", "energy", "exposure", "use_shadow"} <= set(props), kind
    assert "angle" in out["light"]["SUN"] and "shadow_soft_size" in out["light"]["POINT"]
    assert {"shape", "size"} <= set(out["light"]["AREA"])  # 4.5 has no DATA_PT_area of its own
    render = out["render"]
    assert "per_light_bands" in render["RENDER_PT_celbound_shading"]
    assert {
        "outline_width_unit",
        "outline_reference_height",
        "outline_silhouette",
        "outline_depth",
        "outline_normal",
        "outline_angle",
        "outline_object",
        "outline_material",
    } <= set(render["RENDER_PT_celbound_outline"])
    assert render["RENDER_PT_celbound_outline_falloff"] == [
        "use_outline_falloff",
        "outline_falloff_start",
        "outline_falloff_end",
        "outline_falloff_min",
    ]
    assert render["RENDER_PT_celbound_hull"][0] == "hull"
    assert render["RENDER_PT_celbound_antialias"] == ["antialias"]
    assert not any(e.startswith("label:") for e in render["RENDER_PT_celbound_pruning"])
    assert "label:Suspended by per-light bands" in out["pruning_suspended_panel"]
    assert out["view_layer"] == ["use_pass_lighting"]
    for name in ("OBJECT_PT_celbound", "DATA_PT_celbound_light", "VIEWLAYER_PT_celbound_passes"):
        assert name in out["registered"]

    props = out["props"]
    for name, p in props["material"].items():
        assert "identical to unpruned" in p["description"], name
    assert props["material"]["specular_size"]["subtype"] == "ANGLE"
    assert props["material"]["rim_width"]["subtype"] == "FACTOR"
    for p in (props["scene"]["per_light_bands"], props["view_layer"]["use_pass_lighting"]):
        assert "Suspends spatial pruning" in p["description"]
    assert "Per-Light Bands" in props["scene"]["pruning"]["description"]
    assert "Lighting pass" in props["scene"]["pruning"]["description"]
    assert out["defaults"] == {
        "reference_height": 1080,
        "unit": "PIXELS",
        "silhouette": True,
        "visible_shadow": True,
        "use_shadow": True,
        "lighting": False,
    }

    base = ["Image", "Alpha", "Depth", "Normal", "CelBand", "Outline"]
    assert out["outputs"] == base + ["PruneMap"]
    assert out["outputs_lighting"] == base + ["CelLighting"]  # the lighting pass suspends pruning
    assert out["outputs_per_light"] == base and out["outputs_off"] == base
    assert out["after"] == [False, False]


def test_material_controls_change_only_their_pixels(tmp_path):
    out = run_bpy(
        BALL_SCENE
        + """
obj, line = core_passes()
on_ball = (obj == BALL) & ~line
on_ground = obj == GROUND
out["ball_pixels"] = int(on_ball.sum())
base = render("base")
cb.shadows = False
no_shadows = render("no_shadows")
cb.shadows = True
out["shadow_pixels"] = int((changed(base, no_shadows) & on_ground).sum())

m = ball_mat.celbound
m.emission_color, m.emission_strength = (0.25, 0.5, 0.0), 0.8
img = render("emission")
d = img - base
out["emission_changed_off_ball"] = int((changed(img, base) & ~on_ball).sum())
out["emission_on_ball_error"] = float(np.abs(d[on_ball] - np.array([0.2, 0.4, 0.0])).max())
m.emission_strength = 0.0

ground_mat.celbound.receives_shadows = False
img = render("receives")
out["receives_ground_vs_no_shadows"] = float(np.abs(img - no_shadows)[on_ground].max())
out["receives_rest_vs_base"] = float(np.abs(img - base)[~on_ground].max())
ground_mat.celbound.receives_shadows = True

SPEC = (0.1, 0.9, 0.3)
m.use_specular, m.specular_size, m.specular_color = True, math.radians(25.0), SPEC
img = render("specular")
spec = is_color(img, SPEC)
out["specular_pixels"] = int(spec.sum())
out["specular_off_ball"] = int((spec & ~on_ball).sum())
out["specular_changed_not_spec"] = int((changed(img, base) & ~spec).sum())
out["specular_in_base"] = int(is_color(base, SPEC).sum())
m.specular_threshold = 50.0  # no light is that bright: no band
out["specular_high_threshold_diff"] = float(np.abs(render("specular_high") - base).max())
m.use_specular = False

RIM = (0.9, 0.1, 0.9)
m.use_rim, m.rim_width, m.rim_color = True, 0.6, RIM
img = render("rim")
rim = is_color(img, RIM)
out["rim_pixels"] = int(rim.sum())
out["rim_off_ball"] = int((rim & ~on_ball).sum())
out["rim_changed_not_rim"] = int((changed(img, base) & ~rim).sum())
# Distance of each ball pixel to the nearest pixel that is not the ball (the silhouette).
ys, xs = np.nonzero(on_ball)
oy, ox = np.nonzero(obj != BALL)
dist = np.sqrt((ys[:, None] - oy[None]) ** 2 + (xs[:, None] - ox[None]) ** 2).min(axis=1)
rim_at = rim[ys, xs]
out["rim_max_dist"] = float(dist[rim_at].max())
out["interior_max_dist"] = float(dist.max())
out["interior_rim"] = int(rim_at[dist >= 4].sum())
m.rim_facing_light = True
out["rim_facing_pixels"] = int(is_color(render("rim_facing"), RIM).sum())
m.use_rim, m.rim_facing_light = False, False

m.softness = 0.3
img = render("soft")
out["soft_changed_off_ball"] = int((changed(img, base) & ~on_ball).sum())
colors = lambda im: {tuple(np.round(c, 6)) for c in im[on_ball]}
out["soft_colors"], out["hard_colors"] = len(colors(img)), len(colors(base))
hard = np.array(sorted(colors(base)))
lo, hi = hard.min(axis=0) - 1e-6, hard.max(axis=0) + 1e-6
out["soft_outside_band_range"] = int(((img[on_ball] < lo) | (img[on_ball] > hi)).any(axis=-1).sum())
""",
        tmp_path,
    )
    assert out["ball_pixels"] > 200 and out["shadow_pixels"] > 20, out
    # Emission: exactly colour × strength added to the emissive object's shaded pixels, nothing elsewhere.
    assert out["emission_changed_off_ball"] == 0
    assert out["emission_on_ball_error"] < 1e-6
    # Receives Shadows off on the ground: the ground as with shadows off, everything else as before.
    assert out["receives_ground_vs_no_shadows"] == 0.0 and out["receives_rest_vs_base"] == 0.0
    # Specular: pixels of exactly the specular colour on the ball only; a threshold above every light: none.
    assert out["specular_pixels"] > 3 and out["specular_in_base"] == 0
    assert out["specular_off_ball"] == 0 and out["specular_changed_not_spec"] == 0
    assert out["specular_high_threshold_diff"] == 0.0
    # Rim: rim-coloured pixels along the ball's silhouette, none in its interior; fewer facing the light.
    assert out["rim_pixels"] > 10 and out["rim_off_ball"] == 0 and out["rim_changed_not_rim"] == 0
    assert out["rim_max_dist"] <= 4.0 and out["interior_max_dist"] >= 8.0 and out["interior_rim"] == 0, out
    assert 0 < out["rim_facing_pixels"] < out["rim_pixels"]
    # Softness: intermediate colours between the bands' on the ball only.
    assert out["soft_changed_off_ball"] == 0
    assert out["soft_colors"] > out["hard_colors"] + 3 and out["soft_outside_band_range"] == 0, out


def test_object_and_light_controls(tmp_path):
    out = run_bpy(
        BALL_SCENE
        + """
obj, line = core_passes()
on_ball, on_ground = obj == BALL, obj == GROUND
base = render("base")
cb.shadows = False
no_shadows = render("no_shadows")
cb.shadows = True
out["shadow_pixels"] = int((changed(base, no_shadows) & on_ground).sum())

ball.visible_shadow = False  # Blender's ray visibility "Shadow"
img = render("no_cast")
out["cast_ground_vs_no_shadows"] = float(np.abs(img - no_shadows)[on_ground].max())
out["cast_ball_vs_base"] = float(np.abs(img - base)[on_ball].max())
ball.visible_shadow = True

sun.data.use_shadow = False  # the light's "Cast Shadow"
img = render("light_no_shadow")
out["light_vs_no_shadows"] = float(np.abs(img - no_shadows).max())
out["light_vs_base_pixels"] = int(changed(img, base).sum())
sun.data.use_shadow = True

BLUE, GREEN, RED = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)
cb.outline_color = RED
red = render("lines")
lines = is_color(red, RED)
out["lines_total"] = int(lines.sum())
out["lines_on_ball"] = int((lines & on_ball).sum())
ob = ball.celbound
ob.use_outline_color, ob.outline_color = True, BLUE
img = render("object_color")
blue = is_color(img, BLUE)
out["blue"] = int(blue.sum())
out["blue_not_line_before"] = int((blue & ~lines).sum())
out["blue_off_ball"] = int((blue & ~on_ball).sum())
out["red_left"] = int(is_color(img, RED).sum())
ball_mat.celbound.use_outline_color, ball_mat.celbound.outline_color = True, GREEN
img = render("material_color")  # the material's own line colour wins over the object's
out["priority_blue"], out["priority_green"] = int(is_color(img, BLUE).sum()), int(is_color(img, GREEN).sum())
ball_mat.celbound.use_outline_color = False
ob.outline_width = 4.0
out["wide_blue"] = int(is_color(render("object_width"), BLUE).sum())
ob.outline_width = 0.0
ob.outline = False
img = render("object_no_lines")
out["no_lines_blue"] = int(is_color(img, BLUE).sum())
out["no_lines_on_ball"] = int((is_color(img, RED) & on_ball).sum())
out["no_lines_red"] = int(is_color(img, RED).sum())
""",
        tmp_path,
    )
    assert out["shadow_pixels"] > 20, out
    # The ball casts no shadow: the ground as with shadows off; the ball itself unchanged.
    assert out["cast_ground_vs_no_shadows"] == 0.0 and out["cast_ball_vs_base"] == 0.0
    # The only light casts no shadow: the whole frame as with shadows off.
    assert out["light_vs_no_shadows"] == 0.0 and out["light_vs_base_pixels"] >= out["shadow_pixels"]
    # The ball's own line colour: its lines (only) turn blue; the ground's stay red.
    assert out["lines_on_ball"] > 10 and out["lines_total"] > out["lines_on_ball"]
    assert out["blue"] == out["lines_on_ball"] and out["blue_not_line_before"] == 0
    assert out["blue_off_ball"] == 0 and out["red_left"] == out["lines_total"] - out["lines_on_ball"]
    assert out["priority_blue"] == 0 and out["priority_green"] == out["blue"]
    assert out["wide_blue"] > 2 * out["blue"]
    # Lines off on the ball: none of its lines, the ground's unchanged.
    assert out["no_lines_blue"] == 0 and out["no_lines_on_ball"] == 0
    assert out["no_lines_red"] == out["lines_total"] - out["lines_on_ball"]


# A cube in front of a ball, both against the background (no ground), lines in red.
FLOATING_SCENE = """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, -8.0, 1.0), target=(0.0, 0.0, 1.0))
set_world_color(scene, (0.0, 0.2, 0.4))
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.2, location=(0.4, 1.0, 1.0))
bpy.context.object.data.materials.append(principled_material("BallMat", (0.8, 0.3, 0.2)))
bpy.ops.mesh.primitive_cube_add(size=1.2, location=(-0.6, -1.0, 0.8))
bpy.context.object.data.materials.append(principled_material("CubeMat", (0.3, 0.6, 0.3)))
bpy.ops.object.light_add(type="SUN", rotation=(0.5, 0.8, 0.0))
bpy.context.object.data.energy = 3.0
cb = scene.celbound
cb.bounces = 0
cb.outline_color = (1.0, 0.0, 0.0)

def lines():
    render_exr(scene, "f.exr")
    img = read_image("f.exr")[..., :3].astype(np.float64)
    return (np.abs(img - np.array([1.0, 0.0, 0.0])).max(axis=-1) < 1e-6), img

def near(mask):
    '''Pixels with a 4-neighbour in mask.'''
    m = np.zeros_like(mask)
    m[1:] |= mask[:-1]; m[:-1] |= mask[1:]; m[:, 1:] |= mask[:, :-1]; m[:, :-1] |= mask[:, 1:]
    return m
"""


def test_outline_settings(tmp_path):
    out = run_bpy(
        FLOATING_SCENE
        + """
red, img = lines()
background = np.abs(img - np.array([0.0, 0.2, 0.4])).max(axis=-1) < 1e-6
out["background"] = int(background.sum())
out["lines_at_background"] = int((red & near(background)).sum())
out["lines_inside"] = int((red & ~near(background)).sum())
cb.outline_silhouette = False
red_off, _ = lines()
out["off_at_background"] = int((red_off & near(background)).sum())
out["off_inside"] = int((red_off & ~near(background)).sum())
out["off_not_before"] = int((red_off & ~red).sum())
cb.outline_silhouette = True

# Width units at two resolutions: at the reference height 48, 2 px are 2 px; at 96, 4 px. A fraction
# 2/48 of the height is the same. In plain pixels, 2 px stay 2 px.
masks = {}
for unit, width in (("PIXELS", 2.0), ("PIXELS", 4.0), ("REFERENCE", 2.0), ("FRACTION", 2.0 / 48.0)):
    cb.outline_width_unit, cb.outline_width, cb.outline_reference_height = unit, width, 48
    for w, h in ((64, 48), (128, 96)):
        scene.render.resolution_x, scene.render.resolution_y = w, h
        masks[unit, width, h] = lines()[0]
same = lambda a, b: bool(np.array_equal(masks[a], masks[b]))
out["reference_48"] = same(("REFERENCE", 2.0, 48), ("PIXELS", 2.0, 48))
out["reference_96"] = same(("REFERENCE", 2.0, 96), ("PIXELS", 4.0, 96))
out["fraction_48"] = same(("FRACTION", 2.0 / 48.0, 48), ("PIXELS", 2.0, 48))
out["fraction_96"] = same(("FRACTION", 2.0 / 48.0, 96), ("PIXELS", 4.0, 96))
out["pixels_96_differs"] = not same(("PIXELS", 2.0, 96), ("PIXELS", 4.0, 96))
out["count_48"] = int(masks["PIXELS", 2.0, 48].sum())
scene.render.resolution_x, scene.render.resolution_y = 64, 48
cb.outline_width_unit, cb.outline_width, cb.outline_reference_height = "REFERENCE", 4.0, 96
out["reference_96_at_48"] = bool(np.array_equal(lines()[0], masks["PIXELS", 2.0, 48]))  # 4 px at 96: 2 here
cb.outline_width_unit = "PIXELS"
""",
        tmp_path,
    )
    assert out["background"] > 300 and out["lines_at_background"] > 20 and out["lines_inside"] > 5, out
    # Silhouette off: the lines against the background go, the cube/ball lines stay.
    assert out["off_at_background"] <= out["lines_at_background"] // 5, out
    assert out["off_inside"] > 0 and out["off_not_before"] == 0
    # Widths scale with the image height at a reference height, and as fractions of the height.
    assert out["reference_48"] and out["reference_96"] and out["pixels_96_differs"], out
    assert out["fraction_48"] and out["fraction_96"], out
    assert out["reference_96_at_48"] and out["count_48"] > 50, out


def test_outline_depth_falloff(tmp_path):
    out = run_bpy(
        """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, -8.0, 1.0), target=(0.0, 0.0, 1.0))
set_world_color(scene, (0.0, 0.2, 0.4))
mat = principled_material("M", (0.8, 0.3, 0.2))
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.8, location=(-1.2, 0.0, 1.0))  # view depth ~8
bpy.context.object.data.materials.append(mat)
bpy.ops.mesh.primitive_uv_sphere_add(radius=2.0, location=(4.5, 14.0, 1.0))  # view depth ~22
bpy.context.object.data.materials.append(mat)
bpy.ops.object.light_add(type="SUN")
cb = scene.celbound
cb.bounces = 0
cb.outline_color = (1.0, 0.0, 0.0)
cb.outline_width = 3.0
def count():
    render_exr(scene, "d.exr")
    red = np.abs(read_image("d.exr")[..., :3] - np.array([1.0, 0.0, 0.0])).max(axis=-1) < 1e-6
    return int(red[:, :32].sum()), int(red[:, 32:].sum())
out["full"] = count()
cb.use_outline_falloff = True
cb.outline_falloff_start, cb.outline_falloff_end, cb.outline_falloff_min = 10.0, 20.0, 0.3
out["falloff"] = count()
cb.outline_falloff_end = 5.0  # end before start: no falloff
out["inverted"] = count()
""",
        tmp_path,
    )
    (near_full, far_full), (near_off, far_off) = out["full"], out["falloff"]
    assert near_full > 20 and far_full > 20, out
    assert near_off == near_full  # nearer than Start: full width
    assert far_off < 0.6 * far_full, out  # beyond End: 0.3 of the width
    assert out["inverted"] == out["full"]


# Two point lights over a plane seen from above: their pools overlap in the middle.
TWO_LIGHTS = """
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, 0.0, 10.0), target=(0.0, 0.0, 0.0), ortho_scale=8.0)
set_world_color(scene, (0.05, 0.05, 0.05))
bpy.ops.mesh.primitive_plane_add(size=6.0)
bpy.context.object.data.materials.append(principled_material("Ground", (0.5, 0.5, 0.5)))
for x in (-1.2, 1.2):
    bpy.ops.object.light_add(type="POINT", location=(x, 0.0, 1.5))
    bpy.context.object.data.energy = 200.0
    bpy.context.object.data.shadow_soft_size = 0.0
cb = scene.celbound
cb.bounces = 0
cb.outline = False
cb.pruning = "EXACT"

def render(name):
    render_exr(scene, name + ".exr")
    return read_image(name + ".exr")[..., :3].astype(np.float64), dict(cb_engine.last_stats)
"""


def test_per_light_bands(tmp_path):
    out = run_bpy(
        TWO_LIGHTS
        + """
plain, stats = render("plain")
out["plain_suspended"] = stats["pruning_suspended"]
out["plain_pruned_nodes"] = stats.get("nodes_visited", 0)
cb.per_light_bands = True
stacked, stats = render("stacked")
out["suspended"] = stats["pruning_suspended"]
out["summary"] = cb_engine.format_stats(stats, False)  # what Blender's status line shows
luma = lambda im: im.mean(axis=-1)
out["plain_max"], out["stacked_max"] = float(luma(plain).max()), float(luma(stacked).max())
ys, xs = np.nonzero(luma(stacked) >= luma(stacked).max() - 1e-6)
out["brightest_x"] = [int(xs.min()), int(xs.max())]
# Under one light only (x at a light, its far side) the stacked image is no brighter than the plain one.
out["outer_gain"] = float((luma(stacked) - luma(plain))[24, 12])
cb.pruning = "OFF"
_, stats = render("off")
out["off_suspended"] = stats["pruning_suspended"]
""",
        tmp_path,
    )
    assert out["plain_suspended"] is False and out["plain_pruned_nodes"] > 0
    assert out["suspended"] is True and out["off_suspended"] is False
    assert "Pruning suspended" in out["summary"] and "Pruned" not in out["summary"]
    # Stacked bands: the overlap in the middle is brighter than anything the plain bands give.
    assert out["stacked_max"] > out["plain_max"] + 0.05, out
    assert 20 <= out["brightest_x"][0] and out["brightest_x"][1] <= 43, out
    assert out["outer_gain"] <= 1e-6


def test_lighting_pass_in_the_compositor(tmp_path):
    out = run_bpy(
        TWO_LIGHTS
        + """
import celbound
from bpy_helpers import export
tree, layers, composite = compositor(scene)

def composite_of(pass_name):
    tree.links.new(layers.outputs[pass_name], composite)
    img, stats = render(pass_name)
    return img[..., 0], stats

band, stats = composite_of("CelBand")  # the CelBand pass reaches the compositor
out["band_suspended"] = stats["pruning_suspended"]
out["has_lighting_output"] = "CelLighting" in [o.name for o in layers.outputs if o.enabled]
scene.view_layers[0].celbound.use_pass_lighting = True
lighting, stats = composite_of("CelLighting")
out["suspended"] = stats["pruning_suspended"]
_, core_scene, settings, _ = export(scene)
settings.lighting_pass = True
core = celbound.render(core_scene, settings)
out["vs_core"] = float(np.abs(lighting - core.passes["lighting"]).max())
out["band_vs_core"] = float(np.abs(band - core.passes["band"]).max())
surface = core.passes["object"] >= 0
out["background"] = int((~surface).sum())
out["background_max"] = float(np.abs(lighting[~surface]).max())
out["min"], out["max"] = float(lighting[surface].min()), float(lighting[surface].max())
expected = np.clip(np.floor(lighting * cb.bands), 0, cb.bands - 1)
out["band_mismatch"] = int((expected[surface] != band[surface]).sum())
# Near the right light: ambient 0.05 + the lights' E/pi, E = P cos / (4 pi d^2) (8 px per unit).
row, col = 24, 41
x, y = (col + 0.5 - 32) / 8.0, (24 - row - 0.5) / 8.0
d2 = [(x - lx) ** 2 + y**2 + 1.5**2 for lx in (-1.2, 1.2)]
out["near_light"] = float(lighting[row, col])
irradiance = sum(200.0 * (1.5 / math.sqrt(d)) / (4 * math.pi * d) for d in d2)
out["expected_near_light"] = 0.05 + irradiance / math.pi
""",
        tmp_path,
    )
    assert out["band_suspended"] is False and out["has_lighting_output"] is False
    assert out["suspended"] is True
    assert out["vs_core"] == 0.0 and out["band_vs_core"] == 0.0
    assert out["background"] > 100 and out["background_max"] == 0.0
    assert 0.05 <= out["min"] < out["max"] and out["band_mismatch"] == 0, out
    assert abs(out["near_light"] - out["expected_near_light"]) < 0.01 * out["expected_near_light"], out


def test_hull_and_antialias(tmp_path):
    out = run_bpy(
        BALL_SCENE
        + """
obj, line = core_passes()
ball_px = obj == BALL
base = render("base")
HULL = (0.0, 0.2, 1.0)
m = ball_mat.celbound
m.hull, m.hull_width_unit, m.hull_width, m.hull_color = True, "PIXELS", 3.0, HULL
img = render("hull")
hull = is_color(img, HULL)
out["hull_pixels"] = int(hull.sum())
# The shell shows around the ball's silhouette, outside the ball or over its own edge lines.
out["hull_on_ball_interior"] = int((hull & ball_px & ~line).sum())
out["hull_changed_elsewhere"] = int((changed(img, base) & ~hull).sum())
cb.hull = False
out["hull_off_diff"] = float(np.abs(render("hull_off") - base).max())
cb.hull = True
m.hull = False

cb.antialias = 4
img = render("aa")
d = changed(img, base)
out["aa_changed"] = int(d.sum())
# Only where an edge passes: next to a change of object (silhouettes, the ground's border) or of band
# (the shadow's and the terminator's edges) in the core's own passes.
res, _ = core_render(scene)
band = res.passes["band"].astype(np.int64) * 100 + res.passes["object"]
edge = np.zeros(band.shape, bool)
edge[:, 1:] |= band[:, 1:] != band[:, :-1]
edge[:, :-1] |= band[:, 1:] != band[:, :-1]
edge[1:] |= band[1:] != band[:-1]
edge[:-1] |= band[1:] != band[:-1]
lines = res.passes["outline"] > 0
near_line = lines.copy()
for axis in (0, 1):
    for shift in (-1, 1):
        near_line |= np.roll(lines, shift, axis=axis)
out["aa_changed_away_from_edges"] = int((d & ~edge & ~near_line).sum())
out["aa_stats"] = [res.stats["pixels_antialiased"], res.stats["rays_antialias"]]
cb.antialias = 0
""",
        tmp_path,
    )
    assert out["hull_pixels"] > 30
    assert out["hull_on_ball_interior"] < 0.1 * out["hull_pixels"]
    assert out["hull_changed_elsewhere"] == 0
    assert out["hull_off_diff"] == 0.0
    assert out["aa_changed"] > 20
    assert out["aa_changed_away_from_edges"] == 0
    assert out["aa_stats"][0] > 0 and out["aa_stats"][1] == 4 * out["aa_stats"][0]


def test_indirect_estimator_and_irradiance_volumes(tmp_path):
    """Light Paths › Indirect reaches the core (cache by default, path on request, drawn in the panel), and an
    Irradiance Volume light probe sets a probe grid of its size and resolution."""
    out = run_bpy(
        BALL_SCENE
        + """
from celbound_blender import ui
from panel_stub import drawn as drawn_in

cb.bounces = 1
out["drawn"] = drawn_in(ui.RENDER_PT_celbound_light, engine="CELBOUND", scene=scene, view_layer=scene.view_layers[0])
res, desc = core_render(scene)
out["default"] = [res.stats["indirect_probes"], res.stats["rays_bounce"], len(desc.volumes)]
cb.indirect = "PATH"
res, desc = core_render(scene)
out["path"] = [res.stats["indirect_probes"], res.stats["rays_bounce"]]
cb.indirect = "CACHE"
kind = "VOLUME" if bpy.app.version >= (4, 1, 0) else "GRID"
bpy.ops.object.lightprobe_add(type=kind, location=(0.0, 0.0, 1.0))
probe = bpy.context.object
probe.scale = (2.0, 2.0, 1.5)
prefix = "grid_resolution_" if hasattr(probe.data, "grid_resolution_x") else "resolution_"
for axis, n in zip("xyz", (5, 6, 3)):
    setattr(probe.data, prefix + axis, n)
res, desc = core_render(scene)
v = desc.volumes[0]
out["volume"] = [list(v.lo), list(v.hi), list(v.resolution), res.stats["indirect_grids"]]
""",
        tmp_path,
    )
    assert "indirect" in out["drawn"] and "indirect_resolution" in out["drawn"]
    probes, bounce_rays, volumes = out["default"]
    assert probes > 0 and bounce_rays == 0 and volumes == 0
    assert out["path"][0] == 0 and out["path"][1] > 0
    lo, hi, resolution, grids = out["volume"]
    assert lo == pytest.approx([-2.0, -2.0, -0.5], abs=1e-5) and hi == pytest.approx(
        [2.0, 2.0, 2.5], abs=1e-5
    )
    assert resolution == [5, 6, 3] and grids == 2


def test_blender_panels_users_look_for_show_celbound(tmp_path):
    out = run_bpy(
        """
import celbound_blender.ui as ui
from celbound_blender import compat
names = ("EEVEE_WORLD_PT_surface", "EEVEE_MATERIAL_PT_surface", "RENDER_PT_opengl_film")
out["compat"] = {n: "CELBOUND" in getattr(bpy.types, n).COMPAT_ENGINES for n in names if hasattr(bpy.types, n)}
out["threads"] = "RENDER_PT_celbound_threads" in [c.__name__ for c in ui._CLASSES]
celbound_blender.unregister()
out["after"] = {n: "CELBOUND" in getattr(bpy.types, n).COMPAT_ENGINES for n in names if hasattr(bpy.types, n)}
celbound_blender.register()
""",
        tmp_path,
    )
    assert out["compat"] and all(out["compat"].values()), out
    assert len(out["compat"]) == 3 and out["threads"]
    assert not any(out["after"].values())
