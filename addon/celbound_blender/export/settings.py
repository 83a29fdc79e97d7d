"""Render settings: ``scene.celbound`` and Blender's resolution, border and threads → ``RenderSettings``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import celbound
import numpy as np

from .description import ExportError


@dataclass(frozen=True)
class Frame:
    """The full frame (``width × height`` pixels) and the rendered part of it, as Blender's border does it:
    ``x0..x1 × y0..y1`` with a bottom-left origin, x1/y1 exclusive."""

    width: int
    height: int
    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def size(self) -> tuple[int, int]:
        return self.x1 - self.x0, self.y1 - self.y0

    @property
    def is_full(self) -> bool:
        return (self.x0, self.y0, self.x1, self.y1) == (0, 0, self.width, self.height)

    def core_region(self) -> tuple[int, int, int, int] | None:
        """The core's ``region`` (top-left origin) or None for the full frame."""
        if self.is_full:
            return None
        return self.x0, self.height - self.y1, self.x1, self.height - self.y0


def frame_of(render: Any) -> Frame:
    """Resolution percentage and border the way Blender computes them (integer percentage, float32 border
    times size, truncated), so the result matches the render result Blender allocates."""
    width = render.resolution_x * render.resolution_percentage // 100
    height = render.resolution_y * render.resolution_percentage // 100
    if width < 1 or height < 1:
        raise ExportError(f"resolution {width}x{height} is empty")
    if not render.use_border:
        return Frame(width, height, 0, 0, width, height)
    f32 = np.float32
    x0, x1 = (int(f32(v) * f32(width)) for v in (render.border_min_x, render.border_max_x))
    y0, y1 = (int(f32(v) * f32(height)) for v in (render.border_min_y, render.border_max_y))
    if x1 <= x0 or y1 <= y0:
        raise ExportError("the render border is empty")
    return Frame(width, height, x0, y0, x1, y1)


def _outline_units(cb: Any) -> dict[str, Any]:
    """The width unit → the core's ``outline_width_relative`` and ``outline_reference_height``."""
    unit = cb.outline_width_unit
    return {
        "outline_width_relative": unit == "FRACTION",
        "outline_reference_height": cb.outline_reference_height if unit == "REFERENCE" else 0,
    }


def _outline_falloff(cb: Any) -> dict[str, Any]:
    """Depth falloff → start, end, minimum (the core has none while end <= start: both 0 when off)."""
    on = cb.use_outline_falloff
    return {
        "outline_falloff_start": cb.outline_falloff_start if on else 0.0,
        "outline_falloff_end": cb.outline_falloff_end if on else 0.0,
        "outline_falloff_min": cb.outline_falloff_min,
    }


def render_settings(scene: Any, frame: Frame, lighting_pass: bool = False) -> celbound.RenderSettings:
    """``lighting_pass``: also compute the CelLighting pass (the final render, when the view layer asks)."""
    cb = scene.celbound
    threads = cb.threads
    if threads == 0 and scene.render.threads_mode == "FIXED":
        threads = scene.render.threads
    return celbound.RenderSettings(
        width=frame.width,
        height=frame.height,
        region=frame.core_region(),
        bands=cb.bands,
        quantizer=cb.quantizer.lower(),
        tau="auto" if cb.use_auto_tau else cb.tau,
        shadows=cb.shadows,
        bounces=cb.bounces,
        bounce_samples=cb.bounce_samples,
        indirect=cb.indirect.lower(),
        indirect_resolution=cb.indirect_resolution,
        indirect_rays=cb.indirect_rays,
        per_light_bands=cb.per_light_bands,
        antialias=cb.antialias,
        hull=cb.hull,
        lighting_pass=lighting_pass,
        threads=threads,
        seed=cb.seed,
        tile_size=cb.tile_size,
        outline=cb.outline,
        outline_width=cb.outline_width,
        outline_color=tuple(cb.outline_color),
        outline_silhouette=cb.outline_silhouette,
        outline_depth=cb.outline_depth,
        outline_depth_threshold=cb.outline_depth_threshold,
        outline_normal=cb.outline_normal,
        outline_angle=cb.outline_angle,
        outline_object=cb.outline_object,
        outline_material=cb.outline_material,
        **_outline_units(cb),
        **_outline_falloff(cb),
        pruning=cb.pruning.lower(),
        hierarchy=cb.hierarchy.lower(),
        prune_order=cb.prune_order.lower(),
        bvh_cone_split=cb.bvh_cone_split,
        octree_max_depth=cb.octree_max_depth,
        octree_min_primitives=cb.octree_min_primitives,
        paper_verify=cb.paper_verify,
    )


def settings_key(settings: celbound.RenderSettings) -> str:
    """The one key of a render's settings (every setting, the region included): equal keys, equal
    settings. The sync records it with every description; the viewport compares it to start a new job."""
    return repr(sorted(settings.to_dict().items()))
