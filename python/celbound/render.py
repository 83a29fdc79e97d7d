"""One render call through the core, and what it returns."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _core


@dataclass
class RenderResult:
    """``image``: (H, W, 4) float32 linear RGBA, top row first. ``passes``: depth, normal, band, outline,
    object. ``stats``: timings, ray counts and sizes."""

    image: np.ndarray
    passes: dict[str, np.ndarray] = field(default_factory=dict)
    stats: dict[str, float] = field(default_factory=dict)


def render(
    scene: _core.Scene,
    settings: _core.RenderSettings | None = None,
    progress: Callable[[float], object] | None = None,
    cancel: Callable[[], bool] | None = None,
) -> RenderResult:
    """Renders the scene's camera view. The GIL is released while the core works; ``progress`` and
    ``cancel`` are called now and then on this thread; a cancel raises :class:`celbound.CancelledError`."""
    if settings is None:
        settings = _core.RenderSettings()
    image, passes, stats = _core._render(scene, settings, progress, cancel)
    return RenderResult(image=image, passes=dict(passes), stats=dict(stats))
