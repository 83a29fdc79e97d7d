"""Texture coordinates (docs/guide.md, "Textures"): Mapping nodes (Point, Texture, Vector; chained), UV Map
nodes naming a second UV map, and a Texture Coordinate node's UV output between the UV map and an Image
Texture node, bpy wheel (Blender 4.5) against Cycles: four planes under a sun straight down, each with a
4 x 4 checker through other coordinates. Each plane's image divided by its brightest pixel matches Cycles'
within 0.05 in at least 97% of its pixels off texel edges (Cycles' pixel filter blends the pixels an edge
crosses). Coordinates the export does not follow (Generated) are named in the render's warnings."""

from __future__ import annotations


from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_texture_mapping_matches_cycles(tmp_path):
    out = run_bpy(
        f"""
import math
scene = new_scene(192, 48)
img = bpy.data.images.new("Checker", 4, 4, float_buffer=True)
px = np.full((4, 4, 4), 1.0, dtype=np.float32)
px[(np.add.outer(np.arange(4), np.arange(4)) % 2) == 1, :3] = 0.2
px[0, 0, :3] = (1.0, 0.1, 0.1)  # one red texel: a mirror or a turn of the checker shows
img.pixels.foreach_set(px.ravel())
def plane(x, name, chain):
    bpy.ops.mesh.primitive_plane_add(size=2.0, location=(x, 0.0, 0.0))
    me = bpy.context.object.data
    turned = me.uv_layers.new(name="Turned")
    uv = np.empty(len(me.loops) * 2, dtype=np.float32); me.uv_layers[0].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2); turned.data.foreach_set("uv", np.stack([uv[:, 1], 1.0 - uv[:, 0]], 1).ravel())
    me.uv_layers[0].active_render = True
    m = bpy.data.materials.new(name); m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    tex = nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = "Closest"
    links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    socket = tex.inputs["Vector"]
    for kind, settings in chain:
        node = nodes.new(kind)
        for key, value in settings.items():
            if key in node.inputs: node.inputs[key].default_value = value
            else: setattr(node, key, value)
        links.new(node.outputs[0] if kind != "ShaderNodeTexCoord" else node.outputs[settings.get("_out", "UV")], socket)
        socket = node.inputs["Vector"] if "Vector" in node.inputs else None
    me.materials.append(m)
plane(-3.3, "Point", [("ShaderNodeMapping", dict(vector_type="POINT", Location=(0.1, 0.2, 0.0),
      Rotation=(0.0, 0.0, math.radians(25.0)), Scale=(2.0, 1.5, 1.0))), ("ShaderNodeTexCoord", {{}})])
plane(-1.1, "Texture", [("ShaderNodeMapping", dict(vector_type="TEXTURE", Location=(0.25, 0.0, 0.0),
      Rotation=(0.0, 0.0, math.radians(-10.0)), Scale=(0.5, 0.75, 1.0))), ("ShaderNodeUVMap", dict(uv_map="Turned"))])
plane(1.1, "Chain", [("ShaderNodeMapping", dict(vector_type="POINT", Location=(0.5, 0.0, 0.0), Scale=(-1.0, 1.0, 1.0))),
      ("ShaderNodeMapping", dict(vector_type="VECTOR", Rotation=(0.0, 0.0, math.radians(90.0)), Scale=(1.25, 1.25, 1.0))),
      ("ShaderNodeTexCoord", {{}})])
plane(3.3, "UvMap", [("ShaderNodeUVMap", dict(uv_map="Turned"))])
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0; light.angle = 0.0
scene.collection.objects.link(bpy.data.objects.new("Sun", light))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=8.8)
scene.celbound.bands = 2; scene.celbound.bounces = 0; scene.celbound.outline = False
result, desc = core_render(scene)
out["coordinates"] = {{m.name: [m.texture_transform, m.uv_map] for m in desc.materials}}
cb = result.image[..., :3]
render_cycles_reference(scene, "cycles.exr")
cy = read_image("cycles.exr")[..., :3]
from celbound.image import write_png
write_png(r"{tmp_path}/celbound.png", result.image); write_png(r"{tmp_path}/cycles.png", read_image("cycles.exr"))
fractions = []
for x0 in (2, 50, 98, 146):  # each plane's pixels: 2 m of 8.8 m is 43.6 pixels wide, centred at 24 + 48 k
    cols = slice(x0 + 3, x0 + 41)
    a, b = cb[7:41, cols], cy[7:41, cols]
    a, b = a / a.max(), b / b.max()
    edge = near_steps(a, 0.05)
    fractions.append(float(np.mean((np.abs(a - b).max(axis=-1) < 0.05)[~edge])))
out["fractions"] = fractions
# Generated coordinates are not followed: the UV map is used, and the render says so.
m = bpy.data.materials["UvMap"]
gen = m.node_tree.nodes.new("ShaderNodeTexCoord")
m.node_tree.links.new(gen.outputs["Generated"], next(n for n in m.node_tree.nodes if n.type == "TEX_IMAGE").inputs["Vector"])
scene.render.engine = "CELBOUND"
result, desc = core_render(scene)
out["generated"] = [[m.texture_transform, m.uv_map, m.warning] for m in desc.materials if m.name == "UvMap"]
""",
        tmp_path,
        timeout=600,
    )
    print(
        "fraction of pixels within 0.05 of Cycles (point, texture + UV Map, chain, UV Map):", out["fractions"]
    )
    coords = out["coordinates"]
    assert coords["UvMap"] == [None, "Turned"], coords
    assert coords["Texture"][1] == "Turned" and coords["Point"][1] is None and coords["Chain"][1] is None, (
        coords
    )
    assert all(coords[name][0] is not None for name in ("Point", "Texture", "Chain")), coords
    assert min(out["fractions"]) >= 0.97, out["fractions"]
    ((transform, uv_map, warning),) = out["generated"]
    assert transform is None and uv_map is None and "TEX_COORD" in warning, out["generated"]


@needs_bpy
def test_one_uv_map_a_mesh_and_missing_maps_are_reported(tmp_path):
    # One mesh carries one UV map: a first textured material on the render UV map and a second naming
    # "Turned" keep the render UV map (the first textured material's), and the report says so; a UV Map
    # node naming a map the mesh lacks reads the render UV map, reported too.
    out = run_bpy(
        """
scene = new_scene(32, 32)
img = bpy.data.images.new("Checker", 4, 4)
def textured(name, uv_map=None):
    m = bpy.data.materials.new(name); m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    tex = nodes.new("ShaderNodeTexImage"); tex.image = img
    links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    if uv_map is not None:
        node = nodes.new("ShaderNodeUVMap"); node.uv_map = uv_map; links.new(node.outputs[0], tex.inputs["Vector"])
    return m
def plane(name, x, materials):
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(x, 0.0, 0.0))
    ob = bpy.context.object; ob.name = name
    ob.data.uv_layers.new(name="Turned")
    for m in materials: ob.data.materials.append(m)
    if len(materials) > 1: ob.data.polygons[0].material_index = 0
plane("Both", -1.0, [textured("Plain"), textured("Second", "Turned")])
plane("Missing", 1.0, [textured("Nowhere", "NoSuchMap")])
plane("Fine", 3.0, [textured("Second2", "Turned")])
add_camera(scene)
desc, core_scene, settings, frame = export(scene)
out["warnings"] = list(desc.warnings)
""",
        tmp_path,
    )
    warnings = out["warnings"]
    assert any(
        "'Both'" in w and "different UV maps" in w and "'(render UV map)' is used" in w for w in warnings
    ), warnings
    assert any("'Missing'" in w and "'NoSuchMap'" in w for w in warnings), warnings
    assert not any("'Fine'" in w for w in warnings), warnings
