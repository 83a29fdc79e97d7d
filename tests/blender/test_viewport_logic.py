"""Viewport rendered mode cannot run headless; its update logic can: which depsgraph updates re-export,
which only re-render, and which change nothing (the sync's levels), and the worker with a fake core."""

from __future__ import annotations

import importlib
import sys
import threading
import time
import types
from types import SimpleNamespace as NS

import numpy as np

from .conftest import ROOT, needs_bpy, run_bpy

# The add-on's modules as a package whose __init__ (bpy) does not run: viewport.py and sync.py import neither
# bpy nor the core at the top, so they load alone.
_package = types.ModuleType("cb_addon")
_package.__path__ = [str(ROOT / "addon" / "celbound_blender")]
sys.modules.setdefault("cb_addon", _package)
viewport = importlib.import_module("cb_addon.viewport")
sync = importlib.import_module("cb_addon.sync")


def upd(id_type, obj_type="", geometry=False, transform=False, shading=False):
    return NS(
        id=NS(id_type=id_type, type=obj_type),
        is_updated_geometry=geometry,
        is_updated_transform=transform,
        is_updated_shading=shading,
    )


def test_update_levels():
    c = sync.update_level
    assert c([]) == sync.NONE
    assert c([upd("OBJECT", "MESH")]) == sync.NONE  # selection only
    assert c([upd("OBJECT", "MESH", transform=True)]) == sync.EXPORT
    assert c([upd("OBJECT", "CAMERA", transform=True), upd("CAMERA")]) == sync.NONE
    # The Scene alone: an object hidden (eye icon), a collection excluded, Holdout, Material Override, Film
    # › Transparent, the frame or a setting: exported again (the untagged meshes kept unread).
    assert c([upd("SCENE")]) == sync.EXPORT
    assert c([upd("SCENE"), upd("MATERIAL", shading=True)]) == sync.EXPORT
    assert c([upd("SCREEN"), upd("WINDOWMANAGER")]) == sync.NONE
    assert c([upd("LIGHT")]) == sync.EXPORT and c([upd("WORLD")]) == sync.EXPORT


def test_view_change_needs_job():
    session = viewport.ViewportSession()
    key = viewport.ViewKey(10, 10, (1.0,), (2.0,))
    assert session.needs_job(key)
    session.pending, session.view, session.settings_key = viewport.NONE, key, "s"
    session.desc = object()  # exported already
    assert not session.needs_job(key, "s")
    assert session.needs_job(key, "s2")  # render settings edited
    assert session.needs_job(viewport.ViewKey(10, 10, (1.5,), (2.0,)), "s")
    assert session.needs_job(viewport.ViewKey(12, 10, (1.0,), (2.0,)), "s")
    exported = []
    session.export = lambda depsgraph, *args: exported.append(depsgraph)  # type: ignore[method-assign]
    session.update(NS(updates=[upd("SCREEN")]))
    assert not exported and not session.needs_job(key, "s")
    session.update(NS(updates=[upd("SCENE")]))  # the scene's visibility, layer flags, override, film
    assert len(exported) == 1 and session.needs_job(key, "s")


def test_sync_recalc_tags_what_changed():
    """The objects whose geometry changed and the mesh datablocks that did are read again, every other
    object's mesh is kept unread (the viewport's tracked map); a material by its name."""
    moved = NS(
        id=NS(id_type="OBJECT", type="MESH", name="A"), is_updated_geometry=False, is_updated_transform=True
    )
    edited = NS(id=NS(id_type="OBJECT", type="MESH", name="B"), is_updated_geometry=True)
    mesh = NS(id=NS(id_type="MESH", name="MeshC"), is_updated_geometry=True)
    material = NS(id=NS(id_type="MATERIAL", name="M", name_full="M"), is_updated_geometry=False)
    s = sync.BlenderSync(tracked=True)
    assert s.sync_recalc([moved, edited, mesh, material]) == sync.EXPORT
    ids = s.ids
    assert (ids._tagged_objects, ids._tagged_meshes, ids._tagged_materials) == ({"B"}, {"MeshC"}, {"M"})
    # Objects of one name (a local one and one linked from a library) are told apart: by the original's
    # session_uid, without one (3.x) by name_full.
    local = NS(
        id=NS(id_type="OBJECT", name="Cube", name_full="Cube", session_uid=7), is_updated_geometry=True
    )
    linked = NS(id=NS(id_type="OBJECT", name="Cube", name_full="Cube [lib.blend]"), is_updated_geometry=True)
    s = sync.BlenderSync(tracked=True)
    s.sync_recalc([local, linked])
    assert s.ids._tagged_objects == {7, "Cube [lib.blend]"}


def description(transforms, materials=("red",)):
    """A description stand-in with one instance per transform (the fields scene_edit compares)."""
    insts = [
        NS(name=f"O{i}", mesh="m", materials=[0], transform=np.asarray(t, float), options=lambda: ())
        for i, t in enumerate(transforms)
    ]
    mats = [NS(look=lambda m=m: (m,)) for m in materials]
    world = NS(color=(0, 0, 0), strength=1.0, transparent=False)
    return NS(instances=insts, materials=mats, lights=[], world=world, volumes=[], meshes={"m": None})


def test_scene_edit_moves_only_what_moved():
    a = description([np.eye(4), np.eye(4) * 2])
    moved = np.eye(4)
    moved[0, 3] = 1.0
    b = description([np.eye(4), moved])
    assert sync.scene_edit(None, a).rebuild
    edit = sync.scene_edit(a, b)
    assert not edit.rebuild and list(edit.moves) == [1] and edit.summary == "1 moved"
    assert sync.scene_edit(b, b).summary == "kept"
    assert sync.scene_edit(b, description([np.eye(4), moved], ("blue",))).rebuild  # a material changed
    assert sync.scene_edit(b, description([np.eye(4)])).rebuild  # an object went
    c = description([np.eye(4), moved])
    c.instances[0].mesh = "edited"
    remeshed = sync.scene_edit(b, c)
    assert not remeshed.rebuild and remeshed.remeshed == {0: "edited"} and remeshed.summary == "1 remeshed"
    later = sync.scene_edit(b, description([moved, moved]))
    assert later.after(edit).moves.keys() == {0, 1} and later.after(sync.SceneEdit(a, True)).rebuild
    # A light or the world edited: set again in the kept scene, not a rebuild; kept across skipped jobs.
    lit = description([np.eye(4), moved])
    lit.lights = [
        NS(type="SUN", energy=2.0, color=(1, 1, 1), params={}, cast_shadows=True, transform=np.eye(4))
    ]
    relit = sync.scene_edit(b, lit)
    assert not relit.rebuild and relit.relight and relit.summary == "relit"
    dim = description([np.eye(4), moved])
    dim.world = NS(color=(0.2, 0.1, 0.0), strength=0.5, transparent=False)
    assert sync.scene_edit(b, dim).relight and not sync.scene_edit(b, dim).rebuild
    assert sync.scene_edit(b, b).after(relit).relight and not sync.scene_edit(b, b).relight


def test_pass_sizes():
    assert viewport.pass_sizes(1600, 900) == [(8, 200, 113), (4, 400, 225), (2, 800, 450), (1, 1600, 900)]
    assert viewport.pass_sizes(200, 100) == [(4, 50, 25), (2, 100, 50), (1, 200, 100)]
    assert viewport.pass_sizes(20, 20) == [(1, 20, 20)]


class CancelledError(RuntimeError):
    """Stands for celbound.CancelledError (the worker recognises it by name)."""


class FakeCore:
    """render/build/set_camera for ViewportRenderer: each render takes ``pixels × seconds_per_pixel``,
    polling cancel every millisecond as the core polls between tiles; records the thread of every call and
    whether the scene was touched during a render."""

    def __init__(self, seconds_per_pixel=0.0, block=None):
        self.spp = seconds_per_pixel
        self.block = block  # an Event the first render waits for
        self.started = threading.Event()
        self.threads = set()
        self.rendering = False
        self.touched_while_rendering = False
        self.renders, self.builds, self.cameras = [], [], []

    def render(self, scene, settings, cancel):
        self.threads.add(threading.get_ident())
        self.rendering = True
        self.started.set()
        try:
            if self.block is not None:
                self.block.wait(5)
                self.block = None
            end = time.perf_counter() + settings.width * settings.height * self.spp
            while time.perf_counter() < end:
                if cancel():
                    raise CancelledError("cancelled")
                time.sleep(0.001)
            if cancel():
                raise CancelledError("cancelled")
            self.renders.append((scene, settings.width))
            return NS(
                image=np.full((settings.height, settings.width, 4), settings.width, np.float32), stats={}
            )
        finally:
            self.rendering = False

    def apply(self, edit, scene):
        self.threads.add(threading.get_ident())
        self.touched_while_rendering |= self.rendering
        self.builds.append(edit.desc)
        return {"scene": edit.desc}

    def set_camera(self, scene, view, projection):
        self.threads.add(threading.get_ident())
        self.touched_while_rendering |= self.rendering
        self.cameras.append(view)

    def renderer(self):
        return viewport.ViewportRenderer(self.render, self.apply, self.set_camera)


def job(renderer, size=(160, 80), desc=None, view=0):
    passes = [viewport.Pass(d, w, h, NS(width=w, height=h)) for d, w, h in viewport.pass_sizes(*size)]
    edit = None if desc is None else sync.SceneEdit(desc, True)
    return viewport.Job(renderer.next_generation(), ("key", view), view, None, passes, edit=edit)


def test_worker_renders_progressively_off_the_calling_thread():
    core = FakeCore(seconds_per_pixel=1e-6)
    r = core.renderer()
    try:
        r.submit(job(r, (400, 200), desc="D"))
        assert r.wait_idle()
        assert [w for _, w in core.renders] == [50, 100, 200, 400]  # 1/8, 1/4, 1/2, full
        frame = r.newest()
        assert frame.divisor == 1 and frame.image.shape == (200, 400, 4) and frame.image.flags.c_contiguous
        assert r.has_new_frame() and not r.has_new_frame()
        assert threading.get_ident() not in core.threads and len(core.threads) == 1
        assert core.builds == ["D"] and r.scenes_built == 1 and not r.error
    finally:
        r.shutdown()
    assert not r.alive


def test_view_change_cancels_the_running_render_and_starts_coarse():
    core = FakeCore(seconds_per_pixel=2e-5)  # full 400x200: 1.6 s; 1/8: 25 ms
    r = core.renderer()
    try:
        r.submit(job(r, (400, 200), desc="D", view=1))
        assert r.wait_idle(5)
        first_renders = len(core.renders)
        r.submit(job(r, (400, 200), view=2))  # no new scene: only the camera moves
        time.sleep(0.15)  # inside the 1/2 pass
        t0 = time.perf_counter()
        r.submit(job(r, (400, 200), view=3))
        while (f := r.newest()) is None or f.key != ("key", 3):
            time.sleep(0.001)
        first_image = time.perf_counter() - t0
        assert f.divisor == 8 and first_image < 0.2  # the coarse pass, not the 1.6 s full one
        assert r.cancelled >= 1
        r.submit(job(r, (400, 200), view=4))
        assert r.wait_idle(10)
        assert r.newest().key == ("key", 4) and r.newest().divisor == 1
        assert core.builds == ["D"]  # camera moves never rebuild
        assert core.cameras[-1] == 4 and not core.touched_while_rendering
        assert len(core.renders) > first_renders
    finally:
        r.shutdown()


def test_a_waiting_scene_is_built_even_when_a_newer_view_replaces_its_job():
    gate = threading.Event()
    core = FakeCore(block=gate)
    r = core.renderer()
    try:
        r.submit(job(r, desc="D1"))
        assert core.started.wait(5)
        r.submit(job(r, desc="D2", view=1))  # waits behind the blocked render
        r.submit(job(r, view=2))  # replaces it: D2 must still be built
        gate.set()
        assert r.wait_idle(5)
        assert core.builds == ["D1", "D2"] and r.newest().key == ("key", 2)
    finally:
        r.shutdown()


def test_worker_reports_errors_and_goes_on():
    core = FakeCore()
    calls = []

    def failing(scene, settings, cancel):
        calls.append(1)
        if len(calls) == 1:
            raise ValueError("broken")
        return core.render(scene, settings, cancel)

    r = viewport.ViewportRenderer(failing, core.apply, core.set_camera)
    try:
        r.submit(job(r, desc="D"))
        assert r.wait_idle(5) and "broken" in r.error and r.newest() is None
        r.submit(job(r, view=1))
        assert r.wait_idle(5) and r.error == "" and r.newest().key == ("key", 1)
    finally:
        r.shutdown()


def test_shutdown_cancels_a_running_render():
    core = FakeCore(seconds_per_pixel=1e-3)  # would take minutes
    r = core.renderer()
    r.submit(job(r, (400, 200), desc="D"))
    assert core.started.wait(5)
    t0 = time.perf_counter()
    r.shutdown()
    assert not r.alive and time.perf_counter() - t0 < 1.0


def test_session_hands_only_changed_views_to_the_worker():
    core = FakeCore()
    session = viewport.ViewportSession(core.renderer)
    try:
        session.new_edit = sync.SceneEdit("D", True)
        key = viewport.ViewKey(64, 32, (1.0,), (2.0,))
        passes = [viewport.Pass(1, 64, 32, NS(width=64, height=32))]
        for _ in range(3):
            session.request(key, "V", "P", "s", passes)
        assert session.jobs == 1 and session.new_edit is None
        session.request(viewport.ViewKey(64, 32, (1.5,), (2.0,)), "V2", "P", "s", passes)
        assert session.jobs == 2 and session.renderer.wait_idle(5)
        assert core.builds == ["D"] and core.cameras == ["V", "V2"] or core.cameras == ["V2"]
    finally:
        session.free()
    assert session.renderer is None


@needs_bpy
def test_real_depsgraph_updates(tmp_path):
    out = run_bpy(
        """
from celbound_blender import sync
scene = new_scene()
add_camera(scene)
bpy.ops.mesh.primitive_cube_add()
cube = bpy.context.object
mat = principled_material("M", (1, 0, 0)); cube.data.materials.append(mat)
levels = []
def handler(scene, depsgraph):
    levels.append(sync.update_level(depsgraph.updates))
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


@needs_bpy
def test_viewport_export_reads_only_changed_objects(tmp_path):
    out = run_bpy(
        """
from celbound_blender import viewport
scene = new_scene()
add_camera(scene)
monkeys = []
for i in range(10):
    bpy.ops.mesh.primitive_monkey_add(location=(i * 3, 0, 0))
    monkeys.append(bpy.context.object)
session = viewport.ViewportSession()
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
out["first"] = dict(session.last_export)
bpy.app.handlers.depsgraph_update_post.append(lambda scene, depsgraph: session.update(depsgraph))
def step(name, fn):
    fn(); bpy.context.evaluated_depsgraph_get().update(); out[name] = dict(session.last_export)
step("move", lambda: setattr(monkeys[3], "location", (0, 5, 0)))
def edit():
    monkeys[5].data.vertices[0].co.x += 0.5
    monkeys[5].data.update()
step("edit", edit)
out["new_edit"] = session.new_edit is not None and session.new_edit.rebuild  # the first export was never handed over
""",
        tmp_path,
    )
    first, move, edit = out["first"], out["move"], out["edit"]
    assert first["meshes_read"] == 10 and first["meshes_exported"] == 1  # ten equal monkeys: one export
    assert move["meshes_read"] == 0 and move["meshes_kept"] == 10 and move["scene_changed"]
    assert move["core"] == "1 moved" and move["instances_moved"] == ["Suzanne.003"]
    assert edit["meshes_read"] == 1 and edit["meshes_exported"] == 1 and edit["meshes_kept"] == 9
    assert edit["core"] == "1 remeshed" and out["new_edit"]


def test_every_pass_reaches_the_viewport_at_the_region_size():
    """One texture size for every pass (issue #18): coarse passes are repeated nearest-neighbour on the
    worker, so the main thread uploads a region-sized texture each time and never re-specialises."""
    img = np.arange(3 * 2 * 4, dtype=np.float32).reshape(2, 3, 4)  # 3 x 2 pass of a 9 x 5 region
    up = viewport.upscale(img, 9, 5)
    assert up.shape == (5, 9, 4) and up.flags.c_contiguous
    assert (up[0, :3] == img[0, 0]).all() and (up[4, 8] == img[1, 2]).all()
    assert viewport.upscale(up, 9, 5) is up or np.shares_memory(viewport.upscale(up, 9, 5), up)
    core = FakeCore(seconds_per_pixel=1e-7)
    r = core.renderer()
    seen = []
    try:
        r.submit(job(r, (400, 200), desc="D"))
        while len(seen) < 4:
            f = r.newest()
            if f is not None and (not seen or seen[-1] is not f):
                seen.append(f)
            if r.idle and f is not None and f.divisor == 1:
                break
            time.sleep(0.0005)
    finally:
        r.shutdown()
    assert all(f.image.shape == (200, 400, 4) for f in seen)
    assert seen[-1].size == (400, 200)
    assert {f.size for f in seen} <= {(50, 25), (100, 50), (200, 100), (400, 200)}


def test_a_new_view_waits_briefly_for_its_coarse_pass():
    """view_draw's bounded wait (COARSE_WAIT): the coarse pass of a quick scene comes in the same call; a
    slow one returns the old view's image once the time is up."""
    core = FakeCore(seconds_per_pixel=1e-6)  # 1/8 of 400x200: 1.25 ms
    r = core.renderer()
    try:
        r.submit(job(r, (400, 200), desc="D", view=1))
        assert r.wait_idle()
        j = job(r, (400, 200), view=2)
        r.submit(j)
        f = r.wait_frame(j.generation, 0.5)
        assert f.key == ("key", 2) and f.generation == j.generation
        assert r.wait_idle()
        core.spp = 2e-4  # 1/8 pass: 250 ms
        j = job(r, (400, 200), view=3)
        t0 = time.perf_counter()
        r.submit(j)
        f = r.wait_frame(j.generation, 0.04)
        waited = time.perf_counter() - t0
        assert f.key == ("key", 2) and 0.03 < waited < 0.2  # the old image, after at most the timeout
    finally:
        r.shutdown()


def test_viewport_status_line_names_what_the_export_skipped(tmp_path):
    """The viewport's status line carries the export's warnings, as F12's report does: a light of negative
    power rendered without it and said nothing in the viewport (QA)."""
    out = run_bpy(
        """
from celbound_blender import viewport
scene = new_scene()
add_camera(scene)
bpy.ops.mesh.primitive_cube_add()
session = viewport.ViewportSession()
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
out["clean"] = session.warning_text()
bpy.ops.object.light_add(type="POINT", location=(2, -2, 3)); bpy.context.object.data.energy = -100.0
bpy.ops.object.light_add(type="SUN"); bpy.context.object.data.energy = -1.0
dg = bpy.context.evaluated_depsgraph_get(); dg.update()
session.export(dg)
out["skipped"] = session.warning_text()
""",
        tmp_path,
    )
    assert out["clean"] == "", out
    text = out["skipped"]
    assert text.startswith(" | Warning: light ") and "skipped" in text and text.endswith("(+1 more)"), text
