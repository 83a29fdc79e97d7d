"""F12 (issue #18): export progress by object count, Esc during the export, the summary kept in the header
after the result is written, finished tiles written into the render result while the render runs, and a
cancel that keeps them. Blender 4.5 (the bpy wheel), each test in a fresh process; the engine's
``test_break``/``update_progress``/``update_stats``/``end_result`` are wrapped to record what Blender sees."""

from __future__ import annotations

import pytest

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
original_keep = E.keep_summary
def keep_summary(self, text):
    original_keep(self, text)  # the real error_set: a completed render's message, not an error
    record("error_set", (text,))
E.keep_summary = keep_summary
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
    # ... and the message Blender draws in the header after render() returned (its last stats line drops
    # the engine's text): the same summary.
    kept = [e for e in events[last_end:] if e[1] == "error_set"]
    assert [e[2][0] for e in kept] == [last_stats[-1][2][1]]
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


# Finished tiles: every write of the render result's colour during the render, recorded (rows top first).
TILES = """
scene.celbound.outline = False  # no full-frame pass after shading: the tiles are the final colour
scene.celbound.antialias = 0
scene.celbound.tile_size = 16
# Per-pixel bounce rays and no pruning: shading that lasts a few hand-overs at this small size.
scene.celbound.pruning = "OFF"
scene.celbound.bounces = 1
scene.celbound.indirect = "PATH"
scene.celbound.bounce_samples = 256  # shading long enough (~0.2 s) for many hand-overs on any machine
cb_engine.TILE_INTERVAL = 0.0  # a hand-over at every poll of the core (10 ms): many writes for a small frame
writes = []
original_write = cb_result._write_combined
def spy_write(engine, image, rows, height, layer_name):
    y0, y1, x0, x1 = rows
    writes.append((time.perf_counter() - t0, rows, image[y0:y1, x0:x1].copy()))
    original_write(engine, image, rows, height, layer_name)
    record("partial", ())
cb_result._write_combined = spy_write
def assembled():
    frame = np.zeros((180, 320, 4), np.float32)
    for _, (y0, y1, x0, x1), pixels in writes:
        frame[y0:y1, x0:x1] = pixels
    return frame
"""


def test_f12_writes_finished_tiles_before_the_end_and_the_final_image_last(tmp_path):
    out = run_bpy(
        MONKEYS.format(n=20, levels=2)
        + TILES
        + """
render_exr(scene, "t.exr")
final = read_image("t.exr")
out["writes"] = [(t, list(rows)) for t, rows, _ in writes]
out["max_diff"] = float(np.abs(assembled() - final).max())
out["events"] = [e[:2] for e in events]
out["info"] = {k: v for k, v in cb_engine.last_info.items() if k in ("partial_writes", "cancelled")}
out["final_alpha"] = float(final[..., 3].min())
""",
        tmp_path,
    )
    writes = out["writes"]
    assert len(writes) >= 3, writes  # the render window filled in over several writes
    assert out["info"] == {"partial_writes": len(writes)}
    names = [e[1] for e in out["events"]]
    last_partial = max(i for i, n in enumerate(names) if n == "partial")
    assert names.index("end_result") > last_partial  # the complete image comes after every partial write
    # The partial writes, pasted together, are the final image (no lines or anti-aliasing to add).
    assert out["max_diff"] == 0.0 and out["final_alpha"] == 1.0
    print(f"F12 partial writes: {len(writes)}, the first at {writes[0][0] * 1000:.0f} ms")


@pytest.mark.parametrize("keep", ["engine", "merged_tiles_only"])
def test_esc_during_the_render_keeps_the_finished_tiles(tmp_path, keep):
    """Esc after the first writes: the render result keeps the tiles finished by then (Blender's own merge
    of each write; the engine also writes the whole partial frame once more when it stops)."""
    out = run_bpy(
        MONKEYS.format(n=20, levels=2)
        + TILES
        + f"""
if {keep!r} == "merged_tiles_only":
    cb_result.ProgressiveResult.keep = lambda self, partial: None
def test_break(self):
    return len(writes) >= 3  # Esc once three writes are in the render window
E.cancel_requested = test_break
render_exr(scene, "c.exr")  # a cancelled render writes no file: save the render result itself
import os
bpy.data.images["Render Result"].save_render(filepath=os.path.abspath("kept.exr"))
"""
        + """
kept = read_image(os.path.abspath("kept.exr"))
out["info"] = {k: v for k, v in cb_engine.last_info.items() if k != "warnings"}
partial = assembled()
done = partial[..., 3] > 0
out["done_pixels"] = int(done.sum())
out["max_diff_done"] = float(np.abs(kept[done] - partial[done]).max()) if done.any() else -1.0
out["max_rest"] = float(np.abs(kept[~done]).max()) if (~done).any() else 0.0
out["ended"] = sum(1 for e in events if e[1] == "end_result")
out["shape"] = list(kept.shape)
""",
        tmp_path,
    )
    info = out["info"]
    assert info["cancelled"] is True and 0 < info["tiles_done"] < info["tiles_total"], info
    assert out["shape"] == [180, 320, 4]
    assert out["done_pixels"] > 0
    assert out["max_diff_done"] == 0.0  # the finished tiles, in their place (Blender's rows bottom-up)
    assert out["max_rest"] == 0.0  # the rest transparent, not garbage
    assert out["ended"] == 0  # no blank result over them
