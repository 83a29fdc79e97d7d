"""Tooltips (issue #18): every Celbound property says what it does, its unit and whether it suspends
pruning; the material preview is lit. Blender 4.5 (the bpy wheel)."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy

pytestmark = needs_bpy


def test_every_celbound_property_has_a_real_tooltip(tmp_path):
    out = run_bpy(
        """
from celbound_blender import properties
out["props"] = []
for cls in properties._CLASSES:
    for prop in cls.bl_rna.properties:
        if prop.identifier in ("rna_type", "name"):
            continue
        out["props"].append([cls.__name__, prop.identifier, prop.name, prop.description])
""",
        tmp_path,
    )
    props = out["props"]
    assert len(props) >= 60
    bad = []
    for cls, ident, name, desc in props:
        words = desc.replace(".", " ").split()
        if len(words) < 6 or desc.strip().lower() == name.strip().lower():
            bad.append((cls, ident, "too short", desc))
        elif "prun" not in desc.lower():  # "Pruning stays on", "Suspends ... pruning", "With pruning, ..."
            bad.append((cls, ident, "says nothing about pruning", desc))
    assert not bad, "\n".join(map(str, bad))
    suspending = {ident for cls, ident, _, desc in props if "suspend" in desc.lower()}
    assert {"per_light_bands", "pruning", "use_pass_lighting"} <= suspending


def test_material_preview_is_lit(tmp_path):
    out = run_bpy(
        """
import celbound
from celbound_blender import session
from celbound_blender.export.build import build_scene
scene = new_scene(96, 96)
add_camera(scene, location=(0.0, -6.0, 0.0), target=(0.0, 0.0, 0.0))
set_world_color(scene, (0.05, 0.05, 0.05))
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.5)
bpy.context.object.data.materials.append(principled_material("Red", (0.8, 0.2, 0.1)))
desc, core_scene, settings, frame = export(scene)
dark = celbound.render(core_scene, settings).image
session.light_preview(desc)
out["lights"] = [l.type for l in desc.lights]
lit = celbound.render(build_scene(desc), settings).image
out["dark_centre"] = float(dark[40:56, 40:56, :3].mean())
out["lit_max"] = float(lit[20:76, 20:76, :3].sum(-1).max())
out["lit_min"] = float(lit[20:76, 20:76, :3].sum(-1).min())
out["background"] = float(lit[2, 2, :3].sum())
""",
        tmp_path,
    )
    assert out["lights"] == ["sun"]
    # The lit side stands out: the base colour (0.8 + 0.2 + 0.1) on a dark background.
    assert out["lit_max"] > 3 * out["background"] and out["lit_max"] > 0.9 * 1.1
    assert out["lit_max"] > out["lit_min"] * 1.5  # and is banded: a lit side and a shaded one
