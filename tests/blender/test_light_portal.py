"""A Cycles light portal (an area light with *Portal* ticked, ``light.cycles.is_portal``) emits nothing in
Cycles: it only guides the sampling of the world's light through a window. Celbound leaves it out rather
than lighting the scene with it as an area light."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy

BODY = """
for portal in (False, True):
    scene = new_scene(32, 24)
    add_camera(scene)
    bpy.ops.mesh.primitive_plane_add(size=10.0)
    light = bpy.data.lights.new("Window", "AREA"); light.energy = 500.0; light.size = 3.0
    light.cycles.is_portal = portal
    ob = bpy.data.objects.new("Window", light); scene.collection.objects.link(ob); ob.location = (0, 0, 4)
    desc, _, _, _ = export(scene)
    out[str(portal)] = len(desc.lights)
"""


@needs_bpy
def test_a_cycles_light_portal_emits_nothing(tmp_path):
    out = run_bpy(BODY, tmp_path)
    assert out == {"False": 1, "True": 0}
