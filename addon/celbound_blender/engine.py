"""The Celbound RenderEngine: F12, ``blender -b ... -f/-a``, material previews and viewport rendered mode."""

from __future__ import annotations

import time
from typing import Any

import bpy

from . import compat, result, viewport

# The progress bar's share of the export (the core's render fills the rest), and how often the export
# reports (it tests Esc after every object).
EXPORT_SHARE = 0.1
EXPORT_REPORT_INTERVAL = 0.05
# Seconds at least between two writes of finished tiles into the render result during F12.
TILE_INTERVAL = 0.1

# The statistics of the last final render (scripts and the demo read them; Blender shows a summary).
last_stats: dict[str, float] = {}
last_info: dict[str, object] = {}


def format_stats(stats: dict[str, float], kept: bool) -> str:
    parts = [f"Time {stats.get('time_total', 0.0):.2f} s", f"Tris {int(stats.get('triangles_instanced', 0))}"]
    if stats.get("pruning_suspended"):
        parts.append("Pruning suspended (per-light bands or lighting pass)")
    elif "nodes_pruned" in stats:
        parts.append(
            f"Pruned {int(stats['nodes_pruned'])}/{int(stats.get('nodes_visited', 0))} nodes "
            f"({stats.get('pruned_pixel_percent', 0.0):.0f}% px)"
        )
        parts.append(f"Shadow rays skipped {int(stats.get('shadow_rays_skipped', 0))}")
    if kept:
        parts.append(f"Reused {int(stats.get('nodes_reused', 0))} nodes")
    return " | ".join(parts)


class ExportProgress:
    """The export's per-object callback: tests Esc (``test_break``) before every object and, every
    :data:`EXPORT_REPORT_INTERVAL` s, shows "Exporting N/M objects" and moves the progress bar through its
    first :data:`EXPORT_SHARE`. Returns False once Esc was pressed (the export stops)."""

    def __init__(self, engine: Any) -> None:
        self.engine = engine
        self.last = 0.0
        self.calls = 0
        self.reports: list[tuple[int, int]] = []

    def cancelled(self) -> bool:
        """Esc (or Blender quitting): what waits within an object's export asks it too."""
        return bool(self.engine.cancel_requested())

    def __call__(self, done: int, total: int) -> bool:
        self.calls += 1
        if self.engine.cancel_requested():
            return False
        now = time.perf_counter()
        if now - self.last >= EXPORT_REPORT_INTERVAL:
            self.last = now
            self.reports.append((done, total))
            self.engine.show_stats(f"Exporting scene: {done}/{total} objects")
            self.engine.show_progress(EXPORT_SHARE * min(1.0, done / max(total, 1)))
        return True


class ViewsRun:
    """The views of one F12 frame (:func:`.result.render_views`; none without Stereoscopy) as they are
    rendered: the progress bar's share of each, the core's results, and the summary Blender shows."""

    def __init__(self, views: list[str], kept: bool) -> None:
        self.views = views
        self.kept = kept
        self.outs: dict[str, Any] = {}
        self.partial_writes = 0

    def progress_start(self) -> float:
        return EXPORT_SHARE + (1.0 - EXPORT_SHARE) * len(self.outs) / max(len(self.views), 1)

    def progress(self, engine: Any, view: str) -> Any:
        """The core's progress callback for ``view``: the engine's own without Stereoscopy, else the
        view's share of the bar after the views already rendered."""
        if not view:
            return engine.render_progress
        done, count = len(self.outs), max(len(self.views), 1)
        return lambda fraction: engine.render_progress((done + float(fraction)) / count)

    def done(self, view: str, out: Any, partial_writes: int) -> None:
        self.outs[view] = out
        self.partial_writes += partial_writes

    def stats(self) -> dict[str, float]:
        """The last view's statistics, with the render time of all the views rendered so far."""
        last = list(self.outs.values())[-1]
        stats = dict(last.stats)
        if self.views:
            stats["time_total"] = sum(float(o.stats.get("time_total", 0.0)) for o in self.outs.values())
        return stats

    def summary(self) -> str:
        text = format_stats(self.stats(), self.kept)
        if not self.views:
            return text
        return f"Views {len(self.outs)}/{len(self.views)} | {text}"


def _layer_position(depsgraph: Any) -> tuple[bool, bool]:
    """Whether the view layer being rendered is the first and the last one of its scene's frame (the layers
    marked Use for Rendering, in order; the one layer of a Render Single Layer render)."""
    scene = depsgraph.scene
    if getattr(scene.render, "use_single_layer", False):
        return True, True
    names = [layer.name for layer in scene.view_layers if layer.use]
    name = compat.view_layer_name(depsgraph)
    return (not names or names[0] == name), (not names or names[-1] == name)


# Each engine's viewport session, by id(engine), for __del__ (see there).
_viewport_sessions: dict[int, Any] = {}


class CelboundRenderEngine(bpy.types.RenderEngine):
    bl_idname = "CELBOUND"
    bl_label = "Celbound"
    bl_use_preview = True
    bl_use_postprocess = True
    bl_use_eevee_viewport = True  # Material Preview shading mode uses EEVEE

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.viewport = _viewport_sessions[id(self)] = viewport.ViewportSession()
        self.last_header = ""
        self.frame_failed = False  # a view layer of the frame being rendered failed or was cancelled

    # ------------------------------------------------------------------------------------------ final
    def render(self, depsgraph: Any) -> None:
        first, _ = _layer_position(depsgraph)
        if first:
            self.frame_failed = False
        try:
            self._render(depsgraph)
        except Exception as exc:  # never let Blender go down; report instead
            self.frame_failed = True
            from .export.description import ExportError

            from .export.description import ExportCancelled

            self._end_with_empty_result(depsgraph)
            if isinstance(exc, ExportCancelled) or type(exc).__name__ == "CancelledError":
                self.report({"INFO"}, "Celbound: render cancelled")
                last_info.clear()
                last_info["cancelled"] = True
                return
            kind = "" if isinstance(exc, (ExportError, ValueError)) else f"{type(exc).__name__}: "
            self.report({"ERROR"}, f"Celbound: {kind}{exc}")

    def _end_with_empty_result(self, depsgraph: Any) -> None:
        """Ends the frame with a blank result: Blender 4.5 crashes writing an EXR for a frame that has none
        (or one ended with ``cancel=True``). A render cancelled before any tile was shaded (during the
        export, the scene build or visibility) ends here too: an empty (transparent) but valid result of the
        frame's size is what Blender shows and saves. One cancelled later keeps its finished tiles instead
        (``_render``)."""
        try:
            from .export.settings import frame_of

            width, height = frame_of(self.render).size
        except Exception:
            width, height = self.resolution_x, self.resolution_y
        try:  # this view layer's: the layers rendered before it in the frame keep their images
            self.end_result(self.begin_result(0, 0, width, height, layer=compat.view_layer_name(depsgraph)))
        except Exception:
            pass

    def _render(self, depsgraph: Any) -> None:
        import celbound  # noqa: F401  here, so that a missing core is an error report, not a failed add-on

        from . import session
        from .export.build import set_view_camera
        from .export.camera import View, view_of_engine
        from .export.description import ExportCancelled
        from .export.settings import frame_of

        scene = depsgraph.scene
        # The render's settings (RenderEngine.render: bpy finds the RNA property before this class's
        # render()), not the scene's own: a scene a compositor's Render Layers node shows renders at the
        # size of the main scene's frame.
        frame = frame_of(self.render)
        view = View.final(
            compat.camera_override(self, scene), frame, result.lighting_pass_enabled(depsgraph.view_layer),
            preview=self.is_preview,
        )  # fmt: skip
        key = "preview" if self.is_preview else f"{scene.name}/{compat.view_layer_name(depsgraph)}"
        state = session.job_state(key)
        if not self.is_preview:
            last_stats.clear()
            last_info.clear()
        self.show_stats("Exporting scene")
        self.show_progress(0.0)
        t0 = time.perf_counter()
        desc, core_scene, edit = session.prepare_frame(state, depsgraph, view, progress=ExportProgress(self))
        settings = desc.settings
        kept = not edit.rebuild
        warnings = list(dict.fromkeys(desc.warnings))  # each once per render
        for warning in warnings:
            self.report({"WARNING"}, f"Celbound: {warning}")
        t_export = time.perf_counter() - t0
        if self.cancel_requested():
            raise ExportCancelled("render cancelled after the export")
        width, height = frame.size
        layer_name = compat.view_layer_name(depsgraph)
        # Stereoscopy: every view Blender asks for (none without it: the one nameless view, whose camera the
        # export set), each from its own camera into its own view of the result. The scene is the one
        # export's; only its camera changes, as between frames (the core keeps its frame caches).
        views = [] if self.is_preview else result.render_views(self, scene)
        run = ViewsRun(views, kept)
        for view_name in views or [""]:
            if view_name:
                self.active_view_set(view_name)
                camera_object = compat.camera_override(self, scene)
                if camera_object.type != "CAMERA" and scene.render.views_format == "STEREO_3D":
                    warning = f"stereoscopy: {camera_object.name!r} is not a camera object: both eyes render from it unmoved"
                    if warning not in warnings:
                        warnings.append(warning)
                        self.report({"WARNING"}, f"Celbound: {warning}")
                camera = view_of_engine(self, depsgraph, camera_object, frame.width, frame.height)
                set_view_camera(core_scene, camera)
                self.show_stats(f"Rendering view {view_name}")
                self.show_progress(run.progress_start())
            else:
                self.show_stats("Rendering")
                self.show_progress(EXPORT_SHARE)
            if not self._render_view(run, core_scene, settings, width, height, layer_name, view_name):
                return  # cancelled: the finished tiles are kept
        summary = run.summary()
        if not self.is_preview:
            last_stats.update(run.stats())
            report = state.sync.report
            last_info.update(
                time_export=t_export,
                scene_kept=kept,
                meshes_exported=report["meshes_exported"],
                meshes_reused=report["meshes_kept"],
                sync=dict(report),
                frame=scene.frame_current,
                size=(width, height),
                warnings=warnings,
                partial_writes=run.partial_writes,
            )
            if views:
                last_info.update(
                    views=list(views), view_stats={n: dict(o.stats) for n, o in run.outs.items()}
                )
        self.show_progress(1.0)
        self.show_stats(summary)  # after end_result: the header keeps Celbound's summary
        if not self.is_preview and _layer_position(depsgraph)[1] and not self.frame_failed:
            self.keep_summary(summary)  # once a frame: 4.x reports it as an error where a layer failed
        self.last_header = summary

    def _render_view(
        self,
        run: "ViewsRun",
        core_scene: Any,
        settings: Any,
        width: int,
        height: int,
        layer_name: str,
        view: str,
    ) -> bool:
        """Renders the core scene through its camera as set, into the render result's ``view`` ("" without
        Stereoscopy); False when Esc cancelled it (the tiles finished before are kept)."""
        import celbound

        # F12 fills the render window in as tiles finish (a material preview waits for its small image).
        progressive = None
        if not self.is_preview:
            progressive = result.ProgressiveResult(self, width, height, layer_name, view)
        try:
            out = celbound.render(
                core_scene, settings, progress=run.progress(self, view), cancel=self.cancel_requested,
                tiles=progressive, tile_interval=TILE_INTERVAL,
            )  # fmt: skip
        except celbound.CancelledError as error:
            partial = getattr(error, "partial", None)
            if progressive is None or (partial is None and not run.outs):
                raise  # nothing shaded yet: an empty result
            if partial is None:  # a later view, before its first tile: the views rendered stay
                last_info.update(cancelled=True, partial_writes=run.partial_writes)
                self.show_stats(f"Cancelled | views {len(run.outs)}/{len(run.views)} kept")
            else:
                progressive.keep(partial)  # Esc keeps what was rendered
                last_info.update(
                    cancelled=True, tiles_done=partial.tiles_done, tiles_total=partial.tiles_total,
                    partial_writes=run.partial_writes + progressive.writes,
                )  # fmt: skip
                self.show_stats(f"Cancelled | {partial.tiles_done}/{partial.tiles_total} tiles kept")
            if view:
                last_info.update(view=view, views=list(run.views))
            self.report({"INFO"}, "Celbound: render cancelled")
            return False
        run.done(view, out, progressive.writes if progressive else 0)
        # Before end_result too: Blender keeps the engine's last stats line with the finished result.
        self.show_stats(run.summary())
        result.write_result(self, out, width, height, layer_name, **({"view": view} if view else {}))
        return True

    def render_progress(self, fraction: float) -> None:
        """The core's progress (0..1) after the export's share of the bar."""
        self.show_progress(EXPORT_SHARE + (1.0 - EXPORT_SHARE) * float(fraction))

    # Blender's RNA functions, behind Python methods that tests can wrap (an RNA function cannot be
    # overridden on the class).
    def show_stats(self, text: str) -> None:
        self.update_stats("Celbound", text)

    def show_progress(self, fraction: float) -> None:
        self.update_progress(fraction)

    def keep_summary(self, text: str) -> None:
        """Blender draws the render window's header once more after render() returns, without the
        engine's last update_stats text (in 3.4's window only "Frame | Time | Mem" stayed, issue #18); what
        it still adds there is the render result's message (``error_set``, "displayed after the render is
        finished"). Only for a render that completed: 4.x's ``bpy.ops.render.render()`` (exec) reports
        that message as an error when the render was cancelled."""
        self.error_set(text)

    def cancel_requested(self) -> bool:
        """Polled by the core between tiles (Esc in the UI, or a cancelled job)."""
        return bool(self.test_break())

    def update_render_passes(self, scene: Any = None, renderlayer: Any = None) -> None:
        """The view layer's passes, for the render result and the compositor's Render Layers node."""
        if scene is None:
            return
        lighting = result.lighting_pass_enabled(renderlayer)
        for spec in result.passes_for(result.pruning_runs(scene, lighting), lighting):
            self.register_pass(scene, renderlayer, spec.name, spec.channels, spec.chan_id, spec.kind)

    # ------------------------------------------------------------------------------------------ viewport
    def view_update(self, context: Any, depsgraph: Any) -> None:
        """Main thread: classifies the updates and exports what changed (bpy is read only here)."""
        try:
            self.viewport.update(depsgraph, context)
        except Exception as exc:  # never let Blender go down; report instead
            self.viewport.error = f"{type(exc).__name__}: {exc}"
            self.update_stats("Celbound", f"Error: {self.viewport.error}")

    def view_draw(self, context: Any, depsgraph: Any) -> None:
        """Main thread: hands a changed view to the worker and draws its newest image (waits at most
        viewport.COARSE_WAIT, for a new view's coarse pass)."""
        try:
            self.viewport.draw(self, context, depsgraph)
        except Exception as exc:
            self.viewport.error = str(exc)
            self.update_stats("Celbound", f"Error: {exc}")

    def __del__(self) -> None:
        """Blender frees the engine (viewport left Rendered mode, F12 done): stop the viewport's worker. The
        session is found by the object's id: Blender may have freed the engine's own data (its attributes)
        first."""
        session = _viewport_sessions.pop(id(self), None)
        if session is not None:
            try:
                session.free()
            except Exception:
                pass


def _job_handlers() -> tuple[Any, ...]:
    """Where F12 jobs end (session.end_jobs): a render completed or cancelled, a file loaded."""
    h = bpy.app.handlers
    return (h.render_complete, h.render_cancel, h.load_post)


def register() -> None:
    from . import session
    from .export import image_sequence

    bpy.utils.register_class(CelboundRenderEngine)
    image_sequence.register()
    for handlers in _job_handlers():
        if session.end_jobs not in handlers:
            handlers.append(session.end_jobs)


def unregister() -> None:
    from . import session
    from .export import image_sequence

    image_sequence.unregister()
    for handlers in _job_handlers():
        if session.end_jobs in handlers:
            handlers.remove(session.end_jobs)
    bpy.utils.unregister_class(CelboundRenderEngine)
