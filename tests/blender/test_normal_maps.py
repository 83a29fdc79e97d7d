"""Tangent-space normal maps (docs/guide.md, "Normal maps"), bpy wheel (Blender 4.5, and 5.0 in its pass)
against Cycles: a plane seen from above and a UV sphere seen from the side, each under a Principled BSDF
whose Normal is a Normal Map (Tangent space, strength 2 on the plane, 0.8 on the sphere) of an image of
random normals. Cycles' Normal pass (its closures' normal, through a box filter narrow enough to sample each pixel's centre)
is the bent normal at each pixel; Celbound's normal pass must give the same, from Blender's own MikkTSpace
tangents. A Bump node is still named in the report."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_normal_maps_bend_the_normal_as_cycles_does(tmp_path):
    out = run_bpy(
        """
from blender_scene import compositor
scene = new_scene(96, 48)
rng = np.random.default_rng(3)
tilt = rng.normal(size=(8, 8, 3)) * (0.5, 0.5, 0.2) + (0.0, 0.0, 1.0)
tilt /= np.linalg.norm(tilt, axis=-1, keepdims=True)
px = np.ones((8, 8, 4), np.float32); px[..., :3] = 0.5 * tilt + 0.5
img = bpy.data.images.new("Bumps", 8, 8, float_buffer=True); img.colorspace_settings.name = "Non-Color"
img.pixels.foreach_set(px[::-1].ravel())

def mapped(name, interpolation, strength, bump=False):
    m = bpy.data.materials.new(name); m.use_nodes = True; nt = m.node_tree
    bsdf = next(x for x in nt.nodes if x.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Specular IOR Level"].default_value = 0.0  # Cycles' pass: its one (diffuse) closure's normal
    tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img; tex.interpolation = interpolation
    nmap = nt.nodes.new("ShaderNodeNormalMap"); nmap.inputs["Strength"].default_value = strength
    nt.links.new(tex.outputs["Color"], nmap.inputs["Color"])
    if bump:
        b = nt.nodes.new("ShaderNodeBump"); b.name = "Grain"
        nt.links.new(nmap.outputs["Normal"], b.inputs["Normal"]); nt.links.new(b.outputs["Normal"], bsdf.inputs["Normal"])
    else:
        nt.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"])
    return m

bpy.ops.mesh.primitive_plane_add(size=2.0, location=(-1.2, 0.0, 0.0))
bpy.context.object.data.materials.append(mapped("Plane", "Closest", 2.0))  # strength: in tangent space
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.9, location=(1.2, 0.0, 0.0), segments=48, ring_count=24, rotation=(1.5708, 0.0, 0.0))
bpy.ops.object.shade_smooth()
bpy.context.object.data.materials.append(mapped("Sphere", "Linear", 0.8))
bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0.0, 3.0, 0.0))  # out of view
bpy.context.object.data.materials.append(mapped("Bumped", "Linear", 1.0, bump=True))
add_camera(scene, location=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), ortho_scale=4.8)
bpy.ops.object.light_add(type="SUN")
result, desc = core_render(scene)
out["warnings"] = list(desc.warnings)
out["celbound"] = result.passes["normal"].tolist()
out["object"] = result.passes["object"].tolist()
scene.view_layers[0].use_pass_normal = True
tree, layers, composite = compositor(scene)
tree.links.new(layers.outputs["Normal"], composite)
render_cycles_reference(scene, "normal.exr")
out["cycles"] = read_image("normal.exr")[..., :3].tolist()
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    warnings = " | ".join(out["warnings"])
    assert "'Plane'" not in warnings and "'Sphere'" not in warnings, warnings
    assert "the Normal of 'Principled BSDF' (from 'Grain') is not rendered" in warnings, warnings
    celbound, cycles = np.array(out["celbound"]), np.array(out["cycles"])
    covered = np.array(out["object"]) >= 0
    # Inside each object, off its silhouette (Cycles' and Celbound's edge pixels see different surfaces).
    inner = covered.copy()
    for axis in (0, 1):
        for shift in (-1, 1):
            inner &= np.roll(covered, shift, axis=axis)
    plane, sphere = inner[:, :48], inner[:, 48:]
    assert plane.sum() > 1400 and sphere.sum() > 800
    bent = np.linalg.norm(celbound[inner] - np.array([0.0, 0.0, 1.0]), axis=-1)
    assert np.median(bent) > 0.1  # the map does bend
    # The plane: texel by texel (Closest), away from texel edges, where Cycles' filter sees one texel: the
    # same normals to float rounding. The sphere (Linear, strength 0.8): within 0.6° at the median and 2.3°
    # at the 95th percentile (its tangent frames and bilinear look-ups round differently from Cycles').
    texel_centres = np.zeros_like(covered)
    texel_centres[1::5, 1::5] = True  # 20 px a unit: texel k of the plane on pixels 4 + 5k to 8 + 5k
    checks = (
        ("plane", np.pad(plane, ((0, 0), (0, 48))) & texel_centres, 1e-3, 1e-3),
        ("sphere", np.pad(sphere, ((0, 0), (48, 0))), 0.015, 0.04),
    )
    for name, mask, median, p95 in checks:
        error = np.linalg.norm(celbound[mask] - cycles[mask], axis=-1)
        assert mask.sum() > 20, name
        assert np.median(error) < median and np.percentile(error, 95) < p95, (
            name,
            np.percentile(error, [50, 95, 100]),
        )


@needs_bpy
def test_a_normal_map_added_in_the_viewport_reaches_the_kept_scene(tmp_path):
    """The viewport's sync: a Normal Map linked into a material after the first export re-exports that
    object's mesh with tangents (its corner layers change), and the kept core scene renders as one built
    afresh; unlinking it again takes the tangents away."""
    out = run_bpy(
        """
import celbound
from celbound_blender import viewport
from celbound_blender.export.build import apply_edit, build_scene
scene = new_scene(64, 48)
add_camera(scene, location=(0.0, -5.0, 1.0), target=(0.0, 0.0, 0.0))
bpy.ops.mesh.primitive_uv_sphere_add(); bpy.ops.object.shade_smooth()
m = bpy.data.materials.new("Skin"); m.use_nodes = True; nt = m.node_tree
bpy.context.object.data.materials.append(m)
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.3, 0.4))
img = bpy.data.images.new("Bumps", 4, 4, float_buffer=True); img.colorspace_settings.name = "Non-Color"
px = np.ones((4, 4, 4), np.float32); px[..., :3] = np.random.default_rng(1).uniform(0.2, 0.8, (4, 4, 3)); px[..., 2] = 1.0
img.pixels.foreach_set(px.ravel())
settings = celbound.RenderSettings(width=64, height=48, threads=2)
session = viewport.ViewportSession()
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
core = apply_edit(session.new_edit, None); session.new_edit = None
bpy.app.handlers.depsgraph_update_post.append(lambda scene, depsgraph: session.update(depsgraph))
normals = [celbound.render(core, settings).passes["normal"]]
def check(fn):
    global core
    fn()
    bpy.context.evaluated_depsgraph_get().update()
    edit, session.new_edit = session.new_edit, None
    if edit is not None:
        core = apply_edit(edit, core)
    kept, fresh = celbound.render(core, settings), celbound.render(build_scene(session.desc), settings)
    normals.append(kept.passes["normal"])
    return bool(np.array_equal(kept.image, fresh.image)) and all(np.array_equal(kept.passes[k], fresh.passes[k]) for k in fresh.passes)
tex = nt.nodes.new("ShaderNodeTexImage"); tex.image = img
nmap = nt.nodes.new("ShaderNodeNormalMap"); nt.links.new(tex.outputs["Color"], nmap.inputs["Color"])
bsdf = nt.nodes["Principled BSDF"]
out["added"] = check(lambda: nt.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"]))
out["tangents"] = [m.tangents is not None for m in session.desc.meshes.values()]
out["removed"] = check(lambda: nt.links.remove(bsdf.inputs["Normal"].links[0]))
out["tangents_after"] = [m.tangents is not None for m in session.desc.meshes.values()]
out["changed"] = bool(np.abs(normals[1] - normals[0]).max() > 0.1) and bool(np.array_equal(normals[0], normals[2]))
""",
        tmp_path,
    )
    assert "exception" not in out, out.get("exception")
    assert out["added"] and out["removed"], out
    assert out["tangents"] == [True] and out["tangents_after"] == [False], out
    assert out["changed"], out
