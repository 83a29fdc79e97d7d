"""Measures viewport rendered mode in a real Blender window (scripts/viewport_measure.sh starts it under Xvfb):
the UI's longest stall (gaps of a 20 ms heartbeat timer) during a scripted 20-step orbit, the time from a view
change to the first image drawn (the coarse pass) and to the full-resolution one, and, on the Suzanne scene,
moving one object (what the export read again). Everything runs from timers on Blender's main thread, as a
user's events would. Writes JSON to --output and a screenshot (``screen.screenshot``) to --screenshot.

    blender --factory-startup --addons celbound_blender --python scripts/viewport_measure.py -- \\
        --scene cube|suzannes --output out.json [--screenshot shot.png]
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import os
import math
import sys
import time

import bpy
from mathutils import Quaternion

from celbound_blender import viewport

HEARTBEAT = 0.02
ORBIT_STEPS = 20
ORBIT_STEP_INTERVAL = 0.05  # a 1 s drag
SETTLE_TIMEOUT = 60.0


def parse() -> argparse.Namespace:
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--scene", choices=("cube", "suzannes"), default="cube")
    p.add_argument("--output", required=True)
    p.add_argument("--screenshot", default="")
    p.add_argument(
        "--shading",
        choices=("RENDERED", "SOLID"),
        default="RENDERED",
        help="SOLID: the same orbit without Celbound (the window's own cost, a control)",
    )
    return p.parse_args(argv)


def build_scene(kind: str) -> None:
    scene = bpy.context.scene
    scene.render.engine = "CELBOUND"
    if kind == "suzannes":
        for ob in list(scene.objects):
            if ob.type == "MESH":
                bpy.data.objects.remove(ob)
        for i in range(100):
            bpy.ops.mesh.primitive_monkey_add(
                size=0.8, location=((i % 10) * 2.0 - 9.0, (i // 10) * 2.0 - 9.0, 0)
            )
            ob = bpy.context.object
            ob.modifiers.new("Subdivision", "SUBSURF").levels = 2
            ob.modifiers["Subdivision"].render_levels = 2
    bpy.context.view_layer.update()


def view3d() -> tuple[bpy.types.Window, bpy.types.Area, bpy.types.Region, bpy.types.RegionView3D]:
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                region = next(r for r in area.regions if r.type == "WINDOW")
                return window, area, region, area.spaces.active.region_3d
    raise RuntimeError("no 3D view")


class Measure:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.beats: list[float] = []
        self.out: dict[str, object] = {"scene": args.scene, "blender": bpy.app.version_string}
        self.state = self.start
        self.maximised = False
        self.t_state = time.perf_counter()

    # ------------------------------------------------------------------------------ timers
    def heartbeat(self) -> float:
        self.beats.append(time.perf_counter())
        return HEARTBEAT

    def tick(self) -> float | None:
        try:
            nxt = self.state()
        except Exception as exc:  # report and quit: a measurement must not hang
            import traceback

            self.out["error"] = traceback.format_exc()
            print(exc)
            return self.finish()
        return nxt

    def session(self) -> viewport.ViewportSession | None:
        live = [s for s in viewport.SESSIONS if s.renderer is not None]
        return live[-1] if live else None

    def gaps(self, t0: float, t1: float) -> float:
        beats = [b for b in self.beats if t0 <= b <= t1]
        return max((b - a for a, b in zip(beats, beats[1:])), default=float("nan"))

    def wait_for(self, t_change: float, full: bool) -> tuple[float, float] | None:
        """(first image, full resolution) seconds after t_change, once the full one is drawn."""
        s = self.session()
        if s is None:
            return None
        drawn = [(t, d) for t, key, d in s.drawn if t >= t_change and key == s.view]
        if not drawn or (full and not any(d == 1 for _, d in drawn)):
            return None
        first = drawn[0][0] - t_change
        full_t = next((t for t, d in drawn if d == 1), float("nan")) - t_change
        return first, full_t

    # ------------------------------------------------------------------------------ states
    def start(self) -> float:
        window, area, region, rv3d = view3d()
        if not self.maximised and False:
            with bpy.context.temp_override(window=window, area=area, region=region):
                bpy.ops.screen.screen_full_area()
            self.maximised = True
            return 0.5  # the new screen exists after the next redraw
        area.spaces.active.shading.type = self.args.shading
        self.out["region"] = [region.width, region.height]
        self.out["shading"] = self.args.shading
        self.t_switch = time.perf_counter()
        if self.args.shading != "RENDERED":
            self.step = 0
            self.state = self.orbit
            return 1.0
        self.state = self.first_image
        return 0.01

    def first_image(self) -> float:
        r = self.wait_for(self.t_switch, full=True)
        if r is None:
            if time.perf_counter() - self.t_switch > SETTLE_TIMEOUT:
                raise RuntimeError("no image after switching to Rendered")
            return 0.005
        s = self.session()
        self.out["switch_to_rendered"] = {
            "first_image_s": r[0],
            "full_s": r[1],
            "longest_stall_s": self.gaps(self.t_switch, time.perf_counter()),
            "export": dict(s.last_export),
        }
        self.out["region"] = [s.view.width, s.view.height]
        self.step = 0
        self.orbit_t0 = time.perf_counter()
        self.state = self.orbit
        return 0.2

    def rotate(self, degrees: float) -> None:
        _, area, _, rv3d = view3d()
        rv3d.view_rotation = Quaternion((0, 0, 1), math.radians(degrees)) @ rv3d.view_rotation
        area.tag_redraw()

    def orbit(self) -> float:
        if self.step == 0:
            self.orbit_t0 = time.perf_counter()
            self.first_images: list[float] = []
        self.rotate(4.0)
        self.step += 1
        self.t_change = time.perf_counter()
        if self.step < ORBIT_STEPS:
            return ORBIT_STEP_INTERVAL
        self.state = self.orbit_settle
        return 0.005

    def orbit_settle(self) -> float:
        if self.args.shading != "RENDERED":
            if time.perf_counter() - self.t_change < 1.0:
                return 0.05
            stall = self.gaps(self.orbit_t0, time.perf_counter())
            self.out["orbit"] = {"steps": ORBIT_STEPS, "longest_stall_s": stall}
            self.state = self.screenshot
            return 0.1
        r = self.wait_for(self.t_change, full=True)
        if r is None:
            if time.perf_counter() - self.t_change > SETTLE_TIMEOUT:
                raise RuntimeError("no full image after the orbit")
            return 0.005
        now = time.perf_counter()
        s = self.session()
        self.out["orbit"] = {
            "steps": ORBIT_STEPS,
            "step_interval_s": ORBIT_STEP_INTERVAL,
            "longest_stall_s": self.gaps(self.orbit_t0, now),
            "images_drawn": sum(1 for t, _, _ in s.drawn if t >= self.orbit_t0),
            "last_step_first_image_s": r[0],
            "last_step_full_s": r[1],
            "longest_view_draw_s": max((d for t, d in s.draw_times if t >= self.orbit_t0), default=0.0),
        }
        self.singles: list[tuple[float, float]] = []
        self.state = self.single_change
        return 0.3

    def single_change(self) -> float:
        self.rotate(15.0)
        self.t_change = time.perf_counter()
        self.state = self.single_wait
        return 0.002

    def single_wait(self) -> float:
        r = self.wait_for(self.t_change, full=True)
        if r is None:
            return 0.002
        self.singles.append(r)
        if len(self.singles) < 5:
            self.state = self.single_change
            return 0.3
        self.out["view_change"] = {
            "first_image_s": sorted(f for f, _ in self.singles),
            "full_s": sorted(f for _, f in self.singles),
            "longest_stall_s": self.gaps(self.t_change, time.perf_counter()),
        }
        self.state = self.move_object
        return 0.3

    def move_object(self) -> float:
        ob = next(o for o in bpy.context.scene.objects if o.type == "MESH")
        ob.location.z += 0.5
        self.t_change = time.perf_counter()
        self.state = self.move_wait
        return 0.002

    def move_wait(self) -> float:
        s = self.session()
        drawn = [t for t, key, d in s.drawn if t >= self.t_change and d == 1]
        if not drawn:
            if time.perf_counter() - self.t_change > SETTLE_TIMEOUT:
                raise RuntimeError("no image after moving an object")
            return 0.005
        self.out["move_one_object"] = {
            "export": dict(s.last_export),
            "full_s": drawn[0] - self.t_change,
            "longest_stall_s": self.gaps(self.t_change, time.perf_counter()),
            "scenes_built": s.renderer.scenes_built,
        }
        self.state = self.screenshot
        return 0.5

    def screenshot(self) -> float | None:
        self.finish(quit=False)  # the figures first: a failing screenshot must not lose them
        if self.args.screenshot:
            window, area, region, _ = view3d()
            with bpy.context.temp_override(window=window, area=area, region=region):
                bpy.ops.screen.screenshot(filepath=self.args.screenshot)
        bpy.app.timers.register(lambda: bpy.ops.wm.quit_blender() and None, first_interval=0.1)
        return None

    def finish(self, quit: bool = True) -> None:
        s = self.session()
        if s is not None:
            self.out["renderer"] = {
                "passes_done": s.renderer.passes_done,
                "cancelled": s.renderer.cancelled,
                "error": s.renderer.error,
            }
        with open(self.args.output, "w") as f:
            json.dump(self.out, f, indent=1)
        print("viewport_measure:", json.dumps(self.out))
        if quit:
            bpy.app.timers.register(lambda: bpy.ops.wm.quit_blender() and None, first_interval=0.1)
        return None


def main() -> None:
    faulthandler.enable(all_threads=True)
    args = parse()
    build_scene(args.scene)
    m = Measure(args)
    bpy.app.timers.register(m.heartbeat, first_interval=HEARTBEAT, persistent=True)
    bpy.app.timers.register(m.tick, first_interval=float(os.environ.get("CELBOUND_MEASURE_DELAY", "8")))


main()
