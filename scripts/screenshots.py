"""Runs inside a real Blender window (not -b; scripts/screenshots.sh starts it under Xvfb) on the demo scene
saved by scripts/blender_demo.py --save-blend: makes sure the render engine is Celbound, shows the viewport in
Rendered mode through the camera, and saves screenshots of the whole window, of the Render properties and of
the Material properties (of a figure's body), then quits.

    blender --factory-startup --addons celbound_blender demo.blend \
        --python scripts/screenshots.py -- --out DIR
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback

import bpy

ARGS = argparse.Namespace()
STEPS: list = []


def window_and_areas():
    win = bpy.context.window_manager.windows[0]
    areas = {a.type: a for a in win.screen.areas}
    return win, areas


def override(area=None):
    win, _ = window_and_areas()
    kw = dict(window=win, screen=win.screen)
    if area is not None:
        kw.update(area=area, region=next(r for r in area.regions if r.type == "WINDOW"))
    return bpy.context.temp_override(**kw)


def redraw() -> None:
    win, _ = window_and_areas()
    for area in win.screen.areas:
        area.tag_redraw()


def setup() -> None:
    scene = bpy.context.scene
    scene.render.engine = "CELBOUND"
    scene.render.resolution_x, scene.render.resolution_y = 960, 540
    win, areas = window_and_areas()
    if scene.camera is not None:
        view = areas["VIEW_3D"].spaces.active
        view.region_3d.view_perspective = "CAMERA"
        view.shading.type = "RENDERED"
        view.overlay.show_overlays = True
    for ob in bpy.data.objects:  # a figure body, for the Material properties
        ob.select_set(False)
    body = next(
        (ob for ob in bpy.data.objects if ob.active_material and ob.active_material.name.startswith("Body")),
        None,
    )
    if body is not None:
        bpy.context.view_layer.objects.active = body
        body.select_set(True)
    props = areas["PROPERTIES"].spaces.active
    props.context = "RENDER"
    redraw()


def view_all_camera() -> None:
    win, areas = window_and_areas()
    with override(areas["VIEW_3D"]):
        bpy.ops.view3d.view_center_camera()
    redraw()


def full_resolution_drawn() -> bool:
    """Whether the viewport has drawn its full-resolution pass (the progressive passes come first)."""
    import importlib

    viewport = importlib.import_module(
        next(name for name in sys.modules if name.endswith("celbound_blender.viewport"))
    )
    return any(s.drawn and s.drawn[-1][2] == 1 for s in list(viewport.SESSIONS))


def wait_for_full_resolution() -> None:
    """Holds the window shot back (up to a minute) until the viewport shows its full-resolution pass."""
    waited = getattr(wait_for_full_resolution, "waited", 0.0)
    if not full_resolution_drawn() and waited < 60.0:
        wait_for_full_resolution.waited = waited + 0.5  # type: ignore[attr-defined]
        STEPS.insert(0, (wait_for_full_resolution, 0.5))
    redraw()


def shot_window() -> None:
    with override():
        bpy.ops.screen.screenshot(filepath=os.path.join(ARGS.out, "blender-window.png"), check_existing=False)


def shot_render_properties() -> None:
    _, areas = window_and_areas()
    with override(areas["PROPERTIES"]):
        bpy.ops.screen.screenshot_area(
            filepath=os.path.join(ARGS.out, "render-properties.png"), check_existing=False
        )


def show_material() -> None:
    _, areas = window_and_areas()
    areas["PROPERTIES"].spaces.active.context = "MATERIAL"
    redraw()


def scroll_to_celbound_panel() -> None:
    """Past Blender's Surface panel (the node tree's inputs) to the Celbound panel below it."""
    _, areas = window_and_areas()
    with override(areas["PROPERTIES"]):
        bpy.ops.view2d.scroll_down(page=True)
    redraw()


def shot_material_properties() -> None:
    _, areas = window_and_areas()
    with override(areas["PROPERTIES"]):
        bpy.ops.screen.screenshot_area(
            filepath=os.path.join(ARGS.out, "material-properties.png"), check_existing=False
        )


def finish() -> None:
    bpy.ops.wm.quit_blender()


def tick():
    """One step per timer call, with time between steps for Blender to draw (and the viewport to render)."""
    if not STEPS:
        return None
    step, wait = STEPS.pop(0)
    try:
        print("screenshots:", step.__name__, flush=True)
        step()
    except Exception:
        traceback.print_exc()
        os._exit(1)
    return wait


def main() -> None:
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--out", default="out/screenshots")
    p.add_argument("--wait", type=float, default=4.0, help="seconds for Blender to draw between steps")
    p.parse_args(argv, namespace=ARGS)
    ARGS.out = os.path.abspath(ARGS.out)
    os.makedirs(ARGS.out, exist_ok=True)
    w = ARGS.wait
    STEPS.extend(
        [
            (setup, w),
            (view_all_camera, 2 * w),
            (wait_for_full_resolution, 0.5),
            (shot_window, 1.0),
            (shot_render_properties, 1.0),
            (show_material, w),
            (scroll_to_celbound_panel, w),
            (shot_material_properties, 1.0),
            (finish, 1.0),
        ]
    )
    bpy.app.timers.register(tick, first_interval=w)


main()
