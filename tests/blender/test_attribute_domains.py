"""Attribute nodes over face-domain and float attributes (docs/guide.md, "Vertex colours"): Cycles reads a
colour, vector, float, integer, boolean or 2-D attribute of the point, corner or face domain through an
Attribute node (a number as grey, a 2-D vector as (x, y, 0)); Celbound reads them too, instead of rendering black with a report that calls them missing."""

from __future__ import annotations


from .conftest import needs_bpy, run_bpy

BODY = """
from celbound_blender.export import mesh as cb_mesh
new_scene(32, 32)
bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=4, size=2.0)
me = bpy.context.object.data
nf, nl = len(me.polygons), len(me.loops)
face_cols = np.random.default_rng(1).random((nf, 4)).astype(np.float32); face_cols[:, 3] = 1.0
me.attributes.new("fcol", "FLOAT_COLOR", "FACE").data.foreach_set("color", face_cols.ravel())
me.attributes.new("fvec", "FLOAT_VECTOR", "FACE").data.foreach_set("vector", face_cols[:, :3].ravel())
me.attributes.new("pf", "FLOAT", "POINT").data.foreach_set("value", np.linspace(0, 1, len(me.vertices)))
expected = np.zeros((nl, 3), np.float32)
for p in me.polygons:
    expected[p.loop_start:p.loop_start + p.loop_total] = face_cols[p.index, :3]
out["face"] = float(np.abs(cb_mesh.layer_colors(me, "fcol") - expected).max())
out["fvec"] = float(np.abs(cb_mesh.layer_colors(me, "fvec") - expected).max())
grey = np.linspace(0, 1, len(me.vertices))[[l.vertex_index for l in me.loops]]
out["float"] = float(np.abs(cb_mesh.layer_colors(me, "pf") - grey[:, None]).max())
# Integers and booleans read as numbers (grey), 2-D vectors as (x, y, 0), as in Cycles.
corner_point = np.array([l.vertex_index for l in me.loops])
nv = len(me.vertices)
numbers = {
    "INT": np.arange(nv) % 3 - 1,
    "INT8": np.arange(nv) % 5,
    "BOOLEAN": np.arange(nv) % 2 == 1,
}
for data_type, values in numbers.items():
    me.attributes.new(data_type, data_type, "POINT").data.foreach_set("value", values)
    want = values.astype(np.float32)[corner_point][:, None]
    out[data_type] = float(np.abs(cb_mesh.layer_colors(me, data_type) - want).max())
uv_like = np.random.default_rng(2).random((nl, 2)).astype(np.float32)
me.attributes.new("FLOAT2", "FLOAT2", "CORNER").data.foreach_set("vector", uv_like.ravel())
want = np.concatenate([uv_like, np.zeros((nl, 1), np.float32)], axis=1)
out["FLOAT2"] = float(np.abs(cb_mesh.layer_colors(me, "FLOAT2") - want).max())
pairs = np.arange(nf * 2, dtype=np.int32).reshape(nf, 2) - 3
me.attributes.new("INT32_2D", "INT32_2D", "FACE").data.foreach_set("value", pairs.ravel())
want = np.concatenate([pairs.astype(np.float32), np.zeros((nf, 1), np.float32)], axis=1)
want = want[[p.index for p in me.polygons for _ in range(p.loop_total)]]
out["INT32_2D"] = float(np.abs(cb_mesh.layer_colors(me, "INT32_2D") - want).max())
# A sphere whose Attribute node reads a constant face attribute renders as the same colour set as Base Color.
renders = []
for kind in ("attr", "plain"):
    scene = new_scene(64, 48)
    set_world_color(scene, (0.1, 0.1, 0.1))
    add_camera(scene, location=(0, -6, 5), target=(0, 0, 0))
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN")); scene.collection.objects.link(sun)
    sun.rotation_euler = (0.6, 0.2, 0.5)
    bpy.ops.mesh.primitive_uv_sphere_add(location=(0, 0, 0.5)); ob = bpy.context.object
    if kind == "attr":
        a = ob.data.attributes.new("fa", "FLOAT_COLOR", "FACE")
        a.data.foreach_set("color", [0.2, 0.6, 0.9, 1.0] * len(a.data))
        mat = principled_material("A", (1.0, 1.0, 1.0))
        node = mat.node_tree.nodes.new("ShaderNodeAttribute"); node.attribute_name = "fa"
        bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
        mat.node_tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    else:
        mat = principled_material("P", (0.2, 0.6, 0.9))
    ob.data.materials.append(mat)
    result, desc = core_render(scene)
    renders.append(np.asarray(result.image)); out[kind + "_warnings"] = list(desc.warnings)
out["render_diff"] = float(np.abs(renders[0] - renders[1]).max())
"""


@needs_bpy
def test_face_and_float_attributes_are_read(tmp_path):
    out = run_bpy(BODY, tmp_path)
    assert out["face"] < 1e-6 and out["fvec"] < 1e-6  # each face's colour on its own corners
    assert out["float"] < 1e-6  # a float attribute reads as grey
    for data_type in ("INT", "INT8", "BOOLEAN", "FLOAT2", "INT32_2D"):
        assert out[data_type] == 0.0, (data_type, out[data_type])
    assert out["render_diff"] < 1e-6, out
    assert not any("no colour attribute" in w for w in out["attr_warnings"]), out["attr_warnings"]
