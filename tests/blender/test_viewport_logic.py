"""Viewport rendered mode cannot run headless; its update logic can: which depsgraph updates re-export,
which only re-render, and which change nothing."""

from __future__ import annotations

import importlib.util
import sys
from types import SimpleNamespace as NS

from .conftest import ROOT, needs_bpy, run_bpy

spec = importlib.util.spec_from_file_location(
    "cb_viewport", ROOT / "addon" / "celbound_blender" / "viewport.py"
)
viewport = importlib.util.module_from_spec(spec)
sys.modules["cb_viewport"] = viewport  # the module has no bpy import at the top: it loads alone
spec.loader.exec_module(viewport)


def upd(id_type, obj_type="", geometry=False, transform=False, shading=False):
    return NS(
        id=NS(id_type=id_type, type=obj_type),
        is_updated_geometry=geometry,
        is_updated_transform=transform,
        is_updated_shading=shading,
    )


def test_classify_updates():
    c = viewport.classify_updates
    assert c([]) == viewport.NONE
    assert c([upd("OBJECT", "MESH")]) == viewport.NONE  # selection only
    assert c([upd("OBJECT", "MESH", transform=True)]) == viewport.REBUILD
    assert c([upd("OBJECT", "CAMERA", transform=True), upd("CAMERA")]) == viewport.NONE
    assert c([upd("SCENE")]) == viewport.RENDER
    assert c([upd("SCENE"), upd("MATERIAL", shading=True)]) == viewport.REBUILD
    assert c([upd("SCREEN"), upd("WINDOWMANAGER")]) == viewport.NONE
    assert c([upd("LIGHT")]) == viewport.REBUILD and c([upd("WORLD")]) == viewport.REBUILD


def test_view_change_needs_render():
    session = viewport.ViewportSession()
    key = viewport.ViewKey(10, 10, (1.0,), (2.0,))
    assert session.needs_render(key)
    session.pending, session.view, session.image, session.settings_key = viewport.NONE, key, object(), "s"
    assert not session.needs_render(key, "s")
    assert session.needs_render(key, "s2")  # render settings edited
    assert session.needs_render(viewport.ViewKey(10, 10, (1.5,), (2.0,)), "s")
    assert session.needs_render(viewport.ViewKey(12, 10, (1.0,), (2.0,)), "s")
    session.update(NS(updates=[upd("SCENE")]))
    assert session.needs_render(key, "s") and session.pending == viewport.RENDER


@needs_bpy
def test_real_depsgraph_updates(tmp_path):
    out = run_bpy(
        """
from celbound_blender import viewport
scene = new_scene()
add_camera(scene)
bpy.ops.mesh.primitive_cube_add()
cube = bpy.context.object
mat = principled_material("M", (1, 0, 0)); cube.data.materials.append(mat)
levels = []
def handler(scene, depsgraph):
    levels.append(viewport.classify_updates(depsgraph.updates))
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
bpy.app.handlers.depsgraph_update_post.append(handler)
def step(name, fn):
    levels.clear(); fn(); bpy.context.evaluated_depsgraph_get().update(); out[name] = max(levels, default=0)
step("move_cube", lambda: setattr(cube, "location", (1, 0, 0)))
step("move_camera", lambda: setattr(scene.camera, "location", (0, -9, 3)))
step("material", lambda: mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].__setattr__("default_value", (0, 1, 0, 1)))
""",
        tmp_path,
    )
    assert out["move_cube"] == 2 and out["move_camera"] == 0 and out["material"] == 2
