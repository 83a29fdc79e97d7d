"""F12 (issue #18): export progress by object count, Esc during the export, the summary kept in the header
after the result is written. Blender 4.5 (the bpy wheel), each test in a fresh process; the engine's
``test_break``/``update_progress``/``update_stats``/``end_result`` are wrapped to record what Blender sees."""

from __future__ import annotations

from .conftest import needs_bpy, run_bpy

pytestmark = needs_bpy

MONKEYS = """
import time
scene = new_scene(320, 180)
add_camera(scene, location=(0.0, -30.0, 12.0), target=(0.0, 0.0, 0.0))
bpy.ops.object.light_add(type="SUN", rotation=(0.6, 0.3, 0.4))
for i in range({n}):
    bpy.ops.mesh.primitive_monkey_add(size=0.8, location=((i % 10) * 2.0 - 9.0, (i // 10) * 2.0 - 9.0, 0))
    bpy.context.object.modifiers.new("Subdivision", "SUBSURF").levels = {levels}
    bpy.context.object.modifiers["Subdivision"].render_levels = {levels}
E = cb_engine.CelboundRenderEngine
events = []
t0 = time.perf_counter()
def record(name, args):
    plain = [a if isinstance(a, (int, float, str)) else None for a in args]
    events.append((time.perf_counter() - t0, name, plain))
# The engine's wrappers of the RNA functions (headless, nothing shows them anyway).
E.show_progress = lambda self, *args: record("update_progress", args)
E.show_stats = lambda self, *args: record("update_stats", ("Celbound",) + args)
from celbound_blender import result as cb_result
def wrap_end(module, name):
    original = getattr(module, name)
    def spy(*args, **kwargs):
        original(*args, **kwargs)
        record("end_result", ())
    setattr(module, name, spy)
wrap_end(cb_result, "write_result")
wrap_end(E, "_end_with_empty_result")
"""


def test_export_progress_by_object_count_and_summary_after_end_result(tmp_path):
    out = run_bpy(
        MONKEYS.format(n=30, levels=1)
        + """
breaks = []
def test_break(self):
    breaks.append(1)
    return False
E.cancel_requested = test_break
render_exr(scene, "f.exr")
out["events"] = events
out["breaks"] = len(breaks)
out["stats"] = dict(cb_engine.last_stats)
""",
        tmp_path,
    )
    events = out["events"]
    exporting = [e[2][1] for e in events if e[1] == "update_stats" and e[2][1].startswith("Exporting scene:")]
    assert exporting and all(s.endswith("objects") for s in exporting), exporting
    assert any("/3" in s for s in exporting)  # "N/3x objects": the depsgraph's objects (monkeys, camera, sun)
    progress = [e[2][0] for e in events if e[1] == "update_progress"]
    assert progress == sorted(progress) and progress[-1] == 1.0 and progress[0] == 0.0
    assert any(0.0 < p <= 0.1 for p in progress)  # the export's share of the bar
    assert out["breaks"] >= 30  # Esc tested after every object (and by the core between tiles)
    # The last thing Blender is told is Celbound's summary, after the result was written.
    last_end = max(i for i, e in enumerate(events) if e[1] == "end_result")
    last_stats = [e for e in events[last_end:] if e[1] == "update_stats"]
    assert last_stats and last_stats[-1][2][1].startswith("Time ") and "Tris" in last_stats[-1][2][1]
    assert out["stats"]["triangles_instanced"] > 0


def test_esc_during_export_stops_within_half_a_second(tmp_path):
    out = run_bpy(
        MONKEYS.format(n=60, levels=2)
        + """
state = {"calls": 0, "pressed": None}
def test_break(self):
    state["calls"] += 1
    if state["calls"] >= 10 and state["pressed"] is None:
        state["pressed"] = time.perf_counter()  # Esc, as the tenth object is exported
    return state["pressed"] is not None
E.cancel_requested = test_break
render_exr(scene, "c.exr")
out["after_esc"] = time.perf_counter() - state["pressed"]
out["calls"] = state["calls"]
out["info"] = dict(cb_engine.last_info)
out["stats"] = dict(cb_engine.last_stats)
result = bpy.data.images["Render Result"]
out["result_size"] = list(result.size)
out["ended"] = sum(1 for e in events if e[1] == "end_result")
""",
        tmp_path,
    )
    print(f"Esc during the export of 60 subdivided monkeys: stopped after {out['after_esc'] * 1000:.0f} ms")
    assert out["after_esc"] < 0.5
    assert out["calls"] <= 12  # the export stopped at the next object
    assert out["info"] == {"cancelled": True} and out["stats"] == {}
    assert out["ended"] == 1  # an empty but valid result of the frame's size, not none
