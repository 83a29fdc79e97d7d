"""F12 in a real Blender window (run by scripts/f12_measure.sh under Xvfb): 100 subdivided Suzannes at
1920×1080. Two renders, each started as a user's F12 (``render.render('INVOKE_DEFAULT')``: a render job in
its own thread, the render window open):

1. a complete render: the time from F12 to the first finished tiles written into the render result (the
   render window fills in from there), how many such writes, and the time to the complete image;
2. Esc during the export: a real Escape key press (``xdotool``, through the X server, as a user's) as the
   tenth object is exported, and the time until the engine's render() returned;
3. a render stopped at its first partial write (a simulated Esc: the key's own delay is 2.), and what the
   render result kept (saved to cancelled.exr).

Everything is timed from timers on Blender's main thread and from wrappers of the add-on's functions; the
figures are printed as one JSON line (``f12_measure: {...}``) and written to ``--output``."""

from __future__ import annotations

import argparse
import faulthandler
import json
import os
import subprocess
import sys
import time

import bpy
from celbound_blender import engine as cb_engine
from celbound_blender import result as cb_result


def parse() -> argparse.Namespace:
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--output", required=True)
    p.add_argument("--screenshot", default="", help="the render window while it fills in (PNG)")
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument("--count", type=int, default=100)
    p.add_argument("--esc-at", type=int, default=10, help="Esc as this object is exported")
    p.add_argument(
        "--no-3d-view",
        action="store_true",
        help="a control: the main window's 3D view becomes a text editor (nothing big to draw)",
    )
    p.add_argument(
        "--phases",
        default="full,esc,cancel",
        help="renders: full (complete), esc (Esc in the export), cancel (stopped in shading)",
    )
    return p.parse_args(argv)


def build_scene(args: argparse.Namespace) -> None:
    scene = bpy.context.scene
    scene.render.engine = "CELBOUND"
    scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
    scene.render.resolution_percentage = 100
    for ob in list(scene.objects):
        if ob.type == "MESH":
            bpy.data.objects.remove(ob)
    for i in range(args.count):
        bpy.ops.mesh.primitive_monkey_add(size=0.8, location=((i % 10) * 2.0 - 9.0, (i // 10) * 2.0 - 9.0, 0))
        ob = bpy.context.object
        ob.modifiers.new("Subdivision", "SUBSURF").levels = 2
        ob.modifiers["Subdivision"].render_levels = 2
    cam = scene.camera
    cam.location = (0.0, -26.0, 16.0)
    cam.rotation_euler = (0.98, 0.0, 0.0)
    bpy.context.view_layer.update()


class Measure:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.out: dict = {"size": [args.width, args.height], "objects": args.count}
        self.out["no_3d_view"] = args.no_3d_view
        self.phase = "wait"
        self.t_f12 = 0.0
        self.writes: list[float] = []
        self.render_returned: float | None = None
        self.render_entered: float | None = None
        self.export_calls = 0
        self.t_esc: float | None = None
        self.t_break_seen: float | None = None
        self.esc_fallback = False
        self.first_write: float | None = None  # of the complete render (the screenshots start there)
        self.beats: list[float] = []  # a 20 ms heartbeat timer on the main thread (the UI's stalls)
        self.wrap()

    # ------------------------------------------------------------------------ wrappers (job thread)
    def wrap(self) -> None:
        m = self
        original_write = cb_result._write_combined

        def write_combined(*a, **k):
            original_write(*a, **k)
            m.writes.append(time.perf_counter())
            if m.phase == "cancel":
                m.esc_fallback = True  # stop at the first partial write (as an Esc would, without its delay)
            if m.phase == "full" and m.args.screenshot and len(m.writes) == 1:
                m.first_write = time.perf_counter()
                # The X screen every second from the first write on (the main thread is too busy for bpy's
                # screenshot operator while the render runs): render-window-01.png (+1 s) ... -12.png.
                shots = m.args.screenshot.replace(".png", "-$(printf %02d $i).png")
                loop = f'for i in $(seq 1 12); do sleep 1; import -window root "{shots}"; done'
                subprocess.Popen(["sh", "-c", loop])

        cb_result._write_combined = write_combined
        E = cb_engine.CelboundRenderEngine
        original_render = E.render

        def render(self, depsgraph):
            m.render_entered = time.perf_counter()
            try:
                original_render(self, depsgraph)
            finally:
                m.render_returned = time.perf_counter()

        E.render = render
        original_call = cb_engine.ExportProgress.__call__

        def export_progress(self, done, total):
            m.export_calls += 1
            if m.export_calls == 5 and os.environ.get("CELBOUND_F12_MARK"):  # for a profiler to attach
                with open(os.environ["CELBOUND_F12_MARK"], "w") as f:
                    f.write(str(os.getpid()))
            if m.phase == "esc" and m.export_calls == m.args.esc_at and m.t_esc is None:
                m.t_esc = time.perf_counter()
                subprocess.Popen(["xdotool", "key", "Escape"])  # the X server delivers it to Blender
            return original_call(self, done, total)

        cb_engine.ExportProgress.__call__ = export_progress
        original_cancel = E.cancel_requested

        def cancel_requested(self):
            pressed = original_cancel(self)
            if pressed and m.t_esc is not None and m.t_break_seen is None:
                m.t_break_seen = time.perf_counter()  # the first test_break() that saw the Esc
            return m.esc_fallback or pressed

        E.cancel_requested = cancel_requested

    # ------------------------------------------------------------------------ main thread
    def f12(self) -> None:
        window = bpy.context.window_manager.windows[0]
        if self.args.no_3d_view:
            for area in window.screen.areas:
                if area.type == "VIEW_3D":
                    area.type = "TEXT_EDITOR"
        area = max(window.screen.areas, key=lambda a: a.width * a.height)
        self.writes.clear()
        self.render_returned = self.render_entered = None
        self.export_calls = 0
        self.t_f12 = time.perf_counter()
        with bpy.context.temp_override(window=window, area=area):
            bpy.ops.render.render("INVOKE_DEFAULT")

    def heartbeat(self) -> float:
        self.beats.append(time.perf_counter())
        return 0.02

    def longest_gap(self, t0: float, t1: float) -> float:
        """The longest wait between heartbeats that overlaps [t0, t1] (s)."""
        gaps = [b - a for a, b in zip(self.beats, self.beats[1:]) if b >= t0 and a <= t1]
        return max(gaps, default=0.0)

    def tick(self) -> float | None:
        now = time.perf_counter()
        if self.phase == "wait":
            subprocess.run(["xdotool", "mousemove", "800", "500"], check=False)  # keys go under the pointer
            self.phase = "full" if "full" in self.args.phases else "esc_start"
            if self.phase == "full":
                self.f12()
            return 0.02
        if self.phase == "full":
            if self.render_returned is None:
                return 0.02 if now - self.t_f12 < 900 else self.finish("timed out")
            info = dict(cb_engine.last_info)
            stats = dict(cb_engine.last_stats)
            first = self.writes[0] if self.writes else None
            self.out["full"] = {
                "first_partial_after_f12_s": (first - self.t_f12) if first else None,
                "first_partial_after_engine_render_s": (first - self.render_entered) if first else None,
                "partial_writes": len(self.writes),
                "complete_after_f12_s": self.render_returned - self.t_f12,
                "export_s": info.get("time_export"),
                "core_s": stats.get("time_total"),
                "core_stages_s": {k: round(v, 3) for k, v in stats.items() if k.startswith("time_")},
                "triangles": stats.get("triangles_instanced"),
                "writes_after_f12_s": [round(t - self.t_f12, 3) for t in self.writes],
            }
            self.phase = "esc_start"
            if "esc" not in self.args.phases:
                return self.finish()
            return 2.0  # let the render window settle
        if self.phase == "esc_start":
            self.phase = "esc"
            self.f12()
            return 0.02
        if self.phase == "esc":
            if self.render_returned is None:
                if self.t_esc is not None and now - self.t_esc > 10.0 and not self.esc_fallback:
                    self.esc_fallback = True  # the key press did not reach the job: say so, cancel ourselves
                return 0.02 if now - self.t_f12 < 900 else self.finish("timed out")
            seen = self.t_break_seen
            self.out["esc_during_export"] = {
                "key": "simulated (key press not seen in 10 s)" if self.esc_fallback else "xdotool Escape",
                "objects_exported_at_esc": self.args.esc_at,
                "cancelled": bool(cb_engine.last_info.get("cancelled")),
                "export_calls": self.export_calls,
                "stopped_after_esc_s": (self.render_returned - self.t_esc) if self.t_esc else None,
                "test_break_true_after_esc_s": (seen - self.t_esc) if seen else None,
                # The main thread's longest stall from the key press to the first test_break() that saw it.
                "ui_longest_stall_s": self.longest_gap(self.t_esc, seen) if seen and self.t_esc else None,
                "ui_longest_stall_during_export_s": self.longest_gap(self.t_f12, self.render_returned),
                "info": {k: v for k, v in cb_engine.last_info.items() if k != "warnings"},
            }
            self.esc_fallback = False
            if "cancel" not in self.args.phases:
                return self.finish()
            self.phase = "cancel_start"
            return 2.0
        if self.phase == "cancel_start":
            self.phase = "cancel"
            self.f12()
            return 0.02
        if self.phase == "cancel":
            if self.render_returned is None:
                return 0.02 if now - self.t_f12 < 900 else self.finish("timed out")
            self.out["cancel_during_shading"] = self.kept_image()
            return self.finish()
        return None

    def kept_image(self) -> dict:
        """What the render result holds after a render stopped at its first partial write."""
        import numpy as np

        info = {k: v for k, v in cb_engine.last_info.items() if k != "warnings"}
        path = os.path.join(os.path.dirname(os.path.abspath(self.args.output)), "cancelled.exr")
        out: dict = {"info": info, "partial_writes": len(self.writes)}
        try:
            scene = bpy.context.scene
            scene.render.image_settings.file_format = "OPEN_EXR"
            bpy.data.images["Render Result"].save_render(filepath=path)
            img = bpy.data.images.load(path, check_existing=False)
            px = np.empty(img.size[0] * img.size[1] * 4, np.float32)
            img.pixels.foreach_get(px)
            alpha = px.reshape(-1, 4)[:, 3]
            out["size"] = list(img.size)
            out["pixels_kept_fraction"] = float((alpha > 0).mean())
            if info.get("tiles_total"):
                out["tiles_done_fraction"] = info["tiles_done"] / info["tiles_total"]
        except Exception as exc:
            out["error"] = f"{type(exc).__name__}: {exc}"
        return out

    def finish(self, error: str = "") -> None:
        if error:
            self.out["error"] = error
        with open(self.args.output, "w") as f:
            json.dump(self.out, f, indent=1)
        print("f12_measure:", json.dumps(self.out))
        # The screenshots run for 12 s from the first partial write: let them finish.
        wait = 13.0 - (time.perf_counter() - self.first_write) if self.first_write else 0.0
        bpy.app.timers.register(lambda: bpy.ops.wm.quit_blender() and None, first_interval=max(0.5, wait))
        return None


def main() -> None:
    faulthandler.enable(all_threads=True)
    args = parse()
    build_scene(args)
    m = Measure(args)
    bpy.app.timers.register(m.heartbeat, first_interval=1.0, persistent=True)
    bpy.app.timers.register(m.tick, first_interval=float(os.environ.get("CELBOUND_MEASURE_DELAY", "15")))


main()
