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


def write_result(engine: Any, result: Any, width: int, height: int, layer_name: str = "") -> None:
    """Writes every pass the render result has and the core produced. ``width × height`` is the rendered
    region: Blender's result covers the border already, so it starts at (0, 0)."""
    specs = {p.name: p for p in PASSES}
    blender_result = engine.begin_result(0, 0, width, height, layer=layer_name)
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
