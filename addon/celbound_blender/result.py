"""The core's image and passes → Blender's render result (``foreach_set``, bottom row first)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import compat

# Blender's Z pass holds 1e10 where no surface was hit (as Cycles writes); the core gives +inf.
BACKGROUND_DEPTH = 1.0e10


@dataclass(frozen=True)
class PassSpec:
    name: str  # the pass name in Blender
    channels: int
    chan_id: str
    kind: str  # 'COLOR', 'VECTOR' or 'VALUE'
    source: str  # "image" or the core's pass key
    needs_pruning: bool = False  # only while the core prunes
    needs_lighting_pass: bool = False  # only when the view layer asks for it (view_layer.celbound)


PASSES = (
    PassSpec("Combined", 4, "RGBA", "COLOR", "image"),
    PassSpec("Depth", 1, "Z", "VALUE", "depth"),
    PassSpec("Normal", 3, "XYZ", "VECTOR", "normal"),
    PassSpec("CelBand", 1, "X", "VALUE", "band"),
    PassSpec("Outline", 1, "X", "VALUE", "outline"),
    PassSpec("PruneMap", 1, "X", "VALUE", "prune", needs_pruning=True),
    PassSpec("CelLighting", 1, "X", "VALUE", "lighting", needs_lighting_pass=True),
)


def lighting_pass_enabled(view_layer: Any) -> bool:
    """Whether the view layer asks for the CelLighting pass (``view_layer.celbound.use_pass_lighting``)."""
    return view_layer is not None and bool(view_layer.celbound.use_pass_lighting)


def pruning_suspended_reason(scene: Any, lighting_pass: bool) -> str | None:
    """Why the core will not prune although pruning is on (e.g. "per-light bands"), or None: the core's own
    rule (``celbound.pruning_suspended_reason``) on the settings the render would get."""
    import celbound

    from .export.settings import Frame, render_settings

    settings = render_settings(scene, Frame(1, 1, 0, 0, 1, 1), lighting_pass)
    return celbound.pruning_suspended_reason(settings)


def pruning_runs(scene: Any, lighting_pass: bool) -> bool:
    """Whether the core will prune: pruning is on and not suspended (its ``stats["pruning_suspended"]``
    says so after the render)."""
    return scene.celbound.pruning != "OFF" and pruning_suspended_reason(scene, lighting_pass) is None


def passes_for(pruning: bool, lighting_pass: bool = False) -> tuple[PassSpec, ...]:
    """The passes a render has: ``pruning`` whether the core prunes (not suspended), ``lighting_pass``
    whether the view layer asks for CelLighting."""
    return tuple(
        p for p in PASSES if (pruning or not p.needs_pruning) and (lighting_pass or not p.needs_lighting_pass)
    )


def pass_pixels(spec: PassSpec, result: Any) -> np.ndarray | None:
    """(H·W, channels) float32, bottom row first, or None when the core gave no such pass."""
    data = result.image if spec.source == "image" else result.passes.get(spec.source)
    if data is None:
        return None
    arr = np.asarray(data, dtype=np.float32)
    if spec.source == "depth":
        arr = np.where(np.isfinite(arr), arr, np.float32(BACKGROUND_DEPTH))
    arr = arr.reshape(arr.shape[0], arr.shape[1], spec.channels)[::-1]
    return arr.reshape(-1, spec.channels)


def render_views(engine: Any, scene: Any) -> list[str]:
    """The names of the views Blender asks this render for with Stereoscopy on (Stereo 3D: left and right,
    Multi-View: each view whose box is ticked; the render result has exactly those), or [] without it (one
    nameless view, the scene's camera: nothing to set per view)."""
    if not scene.render.use_multiview:
        return []
    return [view.name for view in engine.get_result().views if view.name]  # none ticked: one nameless view


def write_result(
    engine: Any, result: Any, width: int, height: int, layer_name: str = "", view: str = ""
) -> None:
    """Writes every pass the render result has and the core produced. ``width × height`` is the rendered
    region: Blender's result covers the border already, so it starts at (0, 0). ``view``: the stereo or
    multi-view view (:func:`render_views`) the result is of; "" without Stereoscopy."""
    specs = {p.name: p for p in PASSES}
    blender_result = engine.begin_result(0, 0, width, height, layer=layer_name, view=view)
    try:
        layer = blender_result.layers[0]
        for render_pass in layer.passes:
            spec = specs.get(render_pass.name)
            if spec is None:
                continue
            pixels = pass_pixels(spec, result)
            if pixels is None:
                continue
            if pixels.shape[0] != len(render_pass.rect):
                raise RuntimeError(
                    f"pass {spec.name}: {pixels.shape[0]} pixels for a render result of "
                    f"{len(render_pass.rect)}"
                )
            compat.write_pass(render_pass, pixels)
    finally:
        engine.end_result(blender_result)


def _write_combined(
    engine: Any,
    image: np.ndarray,
    rows: tuple[int, int, int, int],
    height: int,
    layer_name: str,
    view: str = "",
) -> None:
    """Writes the colour of ``image`` (the frame's (H, W, 4), top row first) in rows [y0, y1) × columns
    [x0, x1) into the Combined pass of a render result of that rectangle, which Blender merges into the
    frame's result and draws in the render window on ``end_result`` (3.4 and 4.5 alike). Blender counts rows
    from the bottom."""
    y0, y1, x0, x1 = rows
    blender_result = engine.begin_result(x0, height - y1, x1 - x0, y1 - y0, layer=layer_name, view=view)
    try:
        for render_pass in blender_result.layers[0].passes:
            if render_pass.name == "Combined":
                compat.write_pass(render_pass, image[y0:y1, x0:x1][::-1].reshape(-1, 4))
    finally:
        engine.end_result(blender_result)


class ProgressiveResult:
    """The core's ``tiles`` callback for F12 (:func:`celbound.render`): writes each hand-over of finished
    tiles (at most one every ``celbound.render``'s ``tile_interval``) into Blender's render result as the
    render runs, so the render window fills in. Only the colour: the other passes, and the outlines and
    anti-aliasing (full-frame passes after shading), come with the final :func:`write_result`. Each write
    covers the bounding rectangle of the hand-over's tiles, taken from the partial image (so tiles handed
    over earlier inside it are written again, never blanked). ``view``: as :func:`write_result`'s."""

    def __init__(self, engine: Any, width: int, height: int, layer_name: str = "", view: str = "") -> None:
        self.engine = engine
        self.width = width
        self.height = height
        self.layer_name = layer_name
        self.view = view
        self._view = {"view": view} if view else {}  # a render without Stereoscopy calls as it always did
        self.writes = 0
        self.tiles_done = 0
        self.tiles_total = 0

    def __call__(self, tiles: list, partial: Any) -> None:
        if partial.image.shape[:2] != (self.height, self.width):
            return  # not the frame's size (cannot happen with the engine's settings): leave it to the end
        _write_combined(
            self.engine, partial.image, partial.changed, self.height, self.layer_name, **self._view
        )
        self.writes += 1
        self.tiles_done, self.tiles_total = partial.tiles_done, partial.tiles_total

    def keep(self, partial: Any) -> None:
        """A cancelled render: the whole frame's colour from ``partial`` (the tiles finished before Esc; the
        rest transparent), so that the render result holds what was rendered rather than an empty slot."""
        if partial.image.shape[:2] != (self.height, self.width):
            return
        whole = (0, self.height, 0, self.width)
        _write_combined(self.engine, partial.image, whole, self.height, self.layer_name, **self._view)
        self.tiles_done, self.tiles_total = partial.tiles_done, partial.tiles_total
