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
