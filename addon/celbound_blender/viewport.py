"""Viewport rendered mode: the export on Blender's main thread, the core's render on a worker thread.

``view_update`` (main thread) hands the depsgraph updates to the session's :class:`.sync.BlenderSync`, the one
F12 uses too, which exports again only what changed (the meshes of objects whose geometry changed, the
materials edited; every other datablock comes from its cache by datablock); the resulting
:class:`.sync.SceneEdit` (rebuild, or move instances) goes to the worker, which applies it to the core scene.
``view_draw`` (main thread) hands a new view (or new settings) to the worker as a *job* and draws the newest
finished image, at the region's size; it waits only after handing over a new view, at most
:data:`COARSE_WAIT`, for that view's coarse pass. The worker renders each job progressively
(1/8, 1/4, 1/2, then full resolution of the region); a newer job cancels the running render through the
core's cancel callback (the core raises ``CancelledError``). Only the worker touches the core scene after it
is handed over (building it, moving its camera, rendering it), so it is never mutated during a render.
A main-thread timer (:data:`POLL_INTERVAL`) redraws the 3D views when a pass is ready.

The logic (:class:`ViewKey`, :class:`ViewportRenderer` with a fake core, the sync's update levels) is tested
without a window; this module imports neither bpy nor the core at the top.
"""

from __future__ import annotations

import threading
import time
import weakref
from dataclasses import dataclass, field
from typing import Any, Callable

from .sync import EXPORT, NONE, RENDER, BlenderSync

# Progressive passes: the region's size divided by these, coarse first; passes under MIN_PASS_PIXELS wide
# are skipped (a small region starts finer).
DIVISORS = (8, 4, 2, 1)
MIN_PASS_PIXELS = 48
POLL_INTERVAL = 0.02  # seconds between the main-thread checks for a finished pass
# How long view_draw waits, after handing a new view to the worker, for that view's first (coarse) pass, so
# that it is drawn in the same redraw instead of the next one (a redraw under software GL takes 0.5-2 s,
# see bench/RESULTS.md); well under the UI's 100 ms stall budget. 0: never wait.
COARSE_WAIT = 0.04
# Whether view_draw calls RenderEngine.bind_display_space_shader (CELBOUND_VIEWPORT_DISPLAY_SHADER=1: for
# comparisons in scripts/viewport_measure.sh); see ViewportSession._draw_frame.
BIND_DISPLAY_SHADER = __import__("os").environ.get("CELBOUND_VIEWPORT_DISPLAY_SHADER", "") == "1"

# The live sessions, for scripts that measure the viewport (scripts/viewport_measure.py).
SESSIONS: "weakref.WeakSet[ViewportSession]" = weakref.WeakSet()


@dataclass(frozen=True)
class ViewKey:
    """What the image depends on besides the scene: region size and the view and projection matrices."""

    width: int
    height: int
    view: tuple[float, ...]
    projection: tuple[float, ...]

    @staticmethod
    def of(region: Any, region_data: Any) -> "ViewKey":
        flat = lambda m: tuple(round(float(v), 7) for row in m for v in row)  # noqa: E731
        return ViewKey(
            region.width, region.height, flat(region_data.view_matrix), flat(region_data.window_matrix)
        )


def pass_sizes(width: int, height: int) -> list[tuple[int, int, int]]:
    """(divisor, width, height) of each progressive pass of a ``width × height`` region, coarse first."""
    out = []
    for d in DIVISORS:
        w, h = max(1, -(-width // d)), max(1, -(-height // d))
        if d == 1 or w >= MIN_PASS_PIXELS:
            out.append((d, w, h))
    return out


@dataclass
class Pass:
    divisor: int
    width: int
    height: int
    settings: Any  # the core's RenderSettings at this size (made on the main thread, never changed)


@dataclass
class Job:
    """One view to render: the sync's edit to apply to the scene first (or None: keep it as it is), the
    camera and the passes. Made on the main thread, then owned by the worker."""

    generation: int
    key: Any
    view: Any  # world -> camera (4, 4)
    projection: Any
    passes: list[Pass]
    edit: Any = None  # sync.SceneEdit
    submitted: float = field(default_factory=time.perf_counter)


@dataclass
class Frame:
    """A finished pass: ``image`` (H, W, 4) float32, bottom row first, contiguous (ready to upload), at the
    region's size whatever the pass's (a coarse pass is repeated nearest-neighbour on the worker), so the
    viewport draws every pass into a texture of one size; ``size`` is the pass's own (width, height)."""

    image: Any
    divisor: int
    generation: int
    key: Any
    stats: dict
    latency: float  # seconds from the job's submission to this pass
    size: tuple[int, int] = (0, 0)


def upscale(image: Any, width: int, height: int) -> Any:
    """``image`` (h, w, C) repeated nearest-neighbour to (height, width, C), contiguous; ``image`` itself
    when it has that size already. Pass sizes round up (``ceil(size / divisor)``), so every target pixel
    has a source pixel."""
    import numpy as np

    h, w = image.shape[:2]
    if (w, h) == (width, height):
        return np.ascontiguousarray(image)
    rows = np.minimum(np.arange(height) * h // height, h - 1)
    cols = np.minimum(np.arange(width) * w // width, w - 1)
    return np.ascontiguousarray(image[rows][:, cols])


def _core_render(scene: Any, settings: Any, cancel: Callable[[], bool]) -> Any:
    import celbound

    return celbound.render(scene, settings, cancel=cancel)


def _core_apply(edit: Any, scene: Any) -> Any:
    from .export.build import apply_edit

    return apply_edit(edit, scene)


def _core_set_camera(scene: Any, view: Any, projection: Any) -> None:
    scene.set_camera_matrices(view, projection)


class ViewportRenderer:
    """The worker thread. :meth:`submit` replaces the waiting job (an edit not yet applied is carried over,
    merged with the new job's: :meth:`.sync.SceneEdit.after`) and cancels the running render;
    :meth:`newest` is the last finished pass. ``render``, ``apply`` (edit, scene -> scene) and
    ``set_camera`` are the core's (tests pass fakes)."""

    def __init__(
        self,
        render: Callable[[Any, Any, Callable[[], bool]], Any] = _core_render,
        apply: Callable[[Any, Any], Any] = _core_apply,
        set_camera: Callable[[Any, Any, Any], None] = _core_set_camera,
    ) -> None:
        self._render, self._apply, self._set_camera = render, apply, set_camera
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._finished = threading.Condition(self._lock)  # notified with every finished pass
        self._job: Job | None = None  # waiting
        self._generation = 0  # of the newest job submitted
        self._stop = False
        self._busy = False
        self._frame: Frame | None = None
        self._fresh = False  # a frame not yet taken by has_new_frame
        self.scene: Any = None  # only the worker touches it
        self.error = ""
        self.cancelled = 0  # renders cancelled by a newer job
        self.passes_done = 0
        self.scenes_built = 0
        self._thread = threading.Thread(target=self._run, name="celbound-viewport", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------------------------ main thread
    def next_generation(self) -> int:
        with self._lock:
            return self._generation + 1

    def submit(self, job: Job) -> None:
        with self._lock:
            waiting = self._job.edit if self._job is not None else None
            if waiting is not None:  # the waiting job's edit was never applied
                job.edit = waiting if job.edit is None else job.edit.after(waiting)
            self._job = job
            self._generation = job.generation
            self._wake.notify()

    def newest(self) -> Frame | None:
        with self._lock:
            return self._frame

    def wait_frame(self, generation: int, timeout: float) -> Frame | None:
        """The newest pass once one of ``generation`` (or a newer job) is finished, waiting at most
        ``timeout`` s; the newest pass of an older job when the time is up."""
        end = time.perf_counter() + timeout
        with self._lock:
            while self._frame is None or self._frame.generation < generation:
                left = end - time.perf_counter()
                if left <= 0 or self._stop:
                    break
                self._finished.wait(left)
            return self._frame

    def has_new_frame(self) -> bool:
        with self._lock:
            fresh, self._fresh = self._fresh, False
            return fresh

    @property
    def idle(self) -> bool:
        with self._lock:
            return self._job is None and not self._busy

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """For tests and scripts (the viewport itself waits at most COARSE_WAIT, in view_draw)."""
        end = time.perf_counter() + timeout
        while not self.idle:
            if time.perf_counter() > end:
                return False
            time.sleep(0.002)
        return True

    def shutdown(self, timeout: float = 5.0) -> None:
        with self._lock:
            self._stop = True
            self._job = None
            self._wake.notify()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)
        self.scene = None

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    # ------------------------------------------------------------------------------------ worker
    def _cancelled(self, generation: int) -> Callable[[], bool]:
        return lambda: self._stop or self._generation != generation

    def _run(self) -> None:
        while True:
            with self._lock:
                while self._job is None and not self._stop:
                    self._wake.wait()
                if self._stop:
                    return
                job, self._job = self._job, None
                self._busy = True
            try:
                self._do(job)
            except Exception as exc:  # reported in the viewport's header; the thread goes on
                if type(exc).__name__ == "CancelledError":
                    self.cancelled += 1
                else:
                    self.error = f"{type(exc).__name__}: {exc}"
            finally:
                with self._lock:
                    self._busy = False

    def _do(self, job: Job) -> None:
        if job.edit is not None:
            if job.edit.rebuild:
                self.scenes_built += 1
            try:
                self.scene = self._apply(job.edit, self.scene)
            except BaseException:
                self.scene = None  # half edited: the next edit builds it from its (whole) description
                raise
        if self.scene is None:
            return
        self._set_camera(self.scene, job.view, job.projection)
        cancelled = self._cancelled(job.generation)
        width = max(p.width for p in job.passes)
        height = max(p.height for p in job.passes)
        for p in job.passes:
            if cancelled():
                self.cancelled += 1
                return
            out = self._render(self.scene, p.settings, cancelled)
            image = upscale(out.image[::-1], width, height)  # bottom row first, as textures are
            frame = Frame(image, p.divisor, job.generation, job.key, dict(out.stats),
                          time.perf_counter() - job.submitted, (p.width, p.height))  # fmt: skip
            with self._lock:
                self._frame = frame
                self._fresh = True
                self.passes_done += 1
                self.error = ""
                self._finished.notify_all()


class ViewportSession:
    """The viewport's sync (tracked: every depsgraph update goes through it), the worker and the texture of
    the newest pass."""

    def __init__(self, renderer_factory: Callable[[], ViewportRenderer] = ViewportRenderer) -> None:
        self._factory = renderer_factory
        self.renderer: ViewportRenderer | None = None
        self.sync = BlenderSync(tracked=True)
        self.desc: Any = None  # the last description exported
        self.new_edit: Any = None  # exported, not yet handed to the worker
        self.view: ViewKey | None = None  # of the last job
        self.settings_key = ""
        self.pending = EXPORT
        self.texture: Any = None
        self.texture_frame: Frame | None = None
        self._quad: Any = None  # (shader, batch) of a unit quad, made once
        self.upload_times: list[float] = []  # seconds of each texture upload
        self.error = ""
        self.exports = 0
        self.last_export: dict[str, Any] = {}  # the sync's report of the last export
        self.jobs = 0
        self.draws = 0
        self._timer: Callable[[], float | None] | None = None
        self._pass_settings: tuple[Any, list[Pass]] | None = None
        self.drawn: list[tuple[float, Any, int]] = []  # (time, view key, divisor) of each new pass drawn
        self.draw_times: list[tuple[float, float]] = []  # (start, seconds) of each view_draw
        SESSIONS.add(self)

    # ------------------------------------------------------------------------------------ updates
    def update(self, depsgraph: Any, context: Any = None) -> None:
        """``view_update``: the sync tags what changed; exports again (main thread) when the content did."""
        self.pending = max(self.pending, self.sync.sync_recalc(depsgraph.updates))
        if self.pending == EXPORT or self.desc is None:
            self.export(depsgraph, getattr(context, "region_data", None), getattr(context, "region", None))

    def export(self, depsgraph: Any, region_data: Any = None, region: Any = None) -> None:
        from .export.camera import View

        size = (region.width, region.height) if region is not None else (1, 1)
        try:
            desc = self.sync.export(depsgraph, View.region(region_data, *size))
        except Exception as exc:
            self.error = str(exc)
            self.pending = NONE
            return
        self.error = ""
        edit = self.sync.edit(desc)
        self.pending = RENDER  # a new job either way (settings may have changed with the scene)
        self.exports += 1
        self.last_export = dict(self.sync.report)
        print(self.sync.log_line().replace("Celbound sync", "Celbound viewport"))
        self.desc = desc
        if edit.changes:
            self.new_edit = edit.after(self.new_edit)

    # ------------------------------------------------------------------------------------ drawing
    def needs_job(self, key: ViewKey, settings_key: str = "") -> bool:
        """Render settings are compared too: editing them redraws the viewport but does not always send a
        depsgraph update."""
        return self.pending != NONE or key != self.view or settings_key != self.settings_key

    def passes_for(self, scene: Any, key: ViewKey) -> tuple[str, list[Pass]]:
        """The settings key and the passes' settings for a region (made again only when either changes)."""
        from .export.camera import View
        from .export.settings import settings_key as key_of

        def at(w: int, h: int) -> Any:
            return View.region(None, w, h).settings(scene)

        full = at(key.width, key.height)
        settings_key = key_of(full)
        cached = self._pass_settings
        if cached is None or cached[0] != settings_key:
            passes = [
                Pass(d, w, h, full if d == 1 else at(w, h)) for d, w, h in pass_sizes(key.width, key.height)
            ]
            self._pass_settings = cached = (settings_key, passes)
        return cached

    def request(self, key: ViewKey, view: Any, projection: Any, settings_key: str, passes: list[Pass]) -> int:
        """Hands a job to the worker (starting it on first use) unless it would render what the last one
        did; its generation, or 0 when there was nothing new to render."""
        if not self.needs_job(key, settings_key):
            return 0
        if self.renderer is None:
            self.renderer = self._factory()
            self._start_timer()
        job = Job(self.renderer.next_generation(), key, view, projection, passes, edit=self.new_edit)
        self.new_edit = None
        self.renderer.submit(job)
        self.view, self.settings_key, self.pending = key, settings_key, NONE
        self.jobs += 1
        return job.generation

    def draw(self, engine: Any, context: Any, depsgraph: Any) -> None:
        """``view_draw``: waits for the worker only after a new view, at most :data:`COARSE_WAIT`."""
        t0 = time.perf_counter()
        try:
            self._draw(engine, context, depsgraph)
        finally:
            self.draw_times.append((t0, time.perf_counter() - t0))
            del self.draw_times[:-200]

    def _draw(self, engine: Any, context: Any, depsgraph: Any) -> None:
        from .export import camera

        key = ViewKey.of(context.region, context.region_data)
        if self.desc is None or self.error:  # again after an error (a panoramic camera left, say)
            self.export(depsgraph, context.region_data, context.region)
        if self.error:
            engine.update_stats("Celbound", f"Error: {self.error}")
            return
        settings_key, passes = self.passes_for(depsgraph.scene, key)
        view = camera.view_camera(context.region_data, depsgraph)
        generation = self.request(key, view.view, view.projection, settings_key, passes)
        if self.renderer is not None and self.renderer.error:
            engine.update_stats("Celbound", f"Error: {self.renderer.error}")
        if self.renderer is None:
            frame = None
        elif generation and COARSE_WAIT > 0:  # a new view: its coarse pass in this redraw if it is quick
            frame = self.renderer.wait_frame(generation, COARSE_WAIT)
        else:
            frame = self.renderer.newest()
        if frame is None:
            return
        self._draw_frame(engine, depsgraph.scene, frame, key)
        self.draws += 1

    def warning_text(self) -> str:
        """The export's warnings for the viewport's status line (F12 reports each in Blender's report): the
        first, and how many more (a skipped light or object must not go unsaid)."""
        warnings = list(dict.fromkeys(self.desc.warnings)) if self.desc is not None else []
        if not warnings:
            return ""
        more = f" (+{len(warnings) - 1} more)" if len(warnings) > 1 else ""
        return f" | Warning: {warnings[0]}{more}"

    def _draw_frame(self, engine: Any, scene: Any, frame: Frame, key: ViewKey) -> None:
        """Uploads a new pass into a texture of the region's size (:func:`.compat.upload_texture`; every pass
        has that size, see :func:`upscale`) and draws it with one shader and unit quad made once
        (:func:`.compat.image_quad`), scaled to the region. It does not call ``bind_display_space_shader``:
        the batch binds its own image shader anyway, and in Blender 3.4 that call set up an OpenColorIO
        display shader, which gdb caught rebuilding its processor under software GL (issue #18);
        CELBOUND_VIEWPORT_DISPLAY_SHADER=1 calls it again, for comparisons."""
        import gpu

        from . import compat

        if self.texture_frame is not frame:
            t0 = time.perf_counter()
            self.texture = compat.upload_texture(self.texture, frame.image)
            self.upload_times.append(time.perf_counter() - t0)
            del self.upload_times[:-200]
            self.texture_frame = frame
            self.drawn.append((time.perf_counter(), frame.key, frame.divisor))
            del self.drawn[:-200]
            stats = frame.stats
            w, h = frame.size if frame.size != (0, 0) else frame.image.shape[1::-1]
            scale = "" if frame.divisor == 1 else f" (1/{frame.divisor})"
            engine.update_stats(
                "Celbound", f"{w}x{h}{scale} | {stats.get('time_total', 0.0) * 1000:.0f} ms | "
                f"{frame.latency * 1000:.0f} ms after the change{self.warning_text()}"
            )  # fmt: skip
        if self._quad is None:
            self._quad = compat.image_quad()
        shader, batch = self._quad
        gpu.state.blend_set("ALPHA_PREMULT")
        if BIND_DISPLAY_SHADER:
            engine.bind_display_space_shader(scene)
        with gpu.matrix.push_pop():
            gpu.matrix.scale((key.width, key.height))
            shader.bind()
            shader.uniform_sampler("image", self.texture)
            batch.draw(shader)
        if BIND_DISPLAY_SHADER:
            engine.unbind_display_space_shader()
        gpu.state.blend_set("NONE")

    # ------------------------------------------------------------------------------------ lifetime
    def _start_timer(self) -> None:
        try:
            import bpy

            from . import compat
        except ImportError:  # outside Blender (the logic tests load this module alone)
            return

        renderer = self.renderer

        def poll() -> float | None:
            if renderer is None or not renderer.alive or renderer is not self.renderer:
                return None
            if renderer.has_new_frame():
                compat.tag_view3d_redraw()
            return POLL_INTERVAL

        self._timer = poll
        bpy.app.timers.register(poll, first_interval=POLL_INTERVAL)

    def free(self) -> None:
        """The engine is freed (or the viewport left Rendered mode): stop the worker, drop the texture."""
        timer, self._timer = self._timer, None
        if timer is not None:
            try:
                import bpy

                if bpy.app.timers.is_registered(timer):
                    bpy.app.timers.unregister(timer)
            except Exception:
                pass
        renderer, self.renderer = self.renderer, None
        if renderer is not None:
            renderer.shutdown()
        self.texture = self.texture_frame = self._quad = None
