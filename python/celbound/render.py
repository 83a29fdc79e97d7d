"""One render call through the core, and what it returns."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import _core


@dataclass
class RenderResult:
    """``image``: (H, W, 4) float32 linear RGBA, top row first. ``passes``: depth, normal, band, outline,
    object. ``stats``: timings, ray counts and sizes."""

    image: np.ndarray
    passes: dict[str, np.ndarray] = field(default_factory=dict)
    stats: dict[str, float] = field(default_factory=dict)


class Tile(NamedTuple):
    """A tile whose shading is done: ``[x0, x1) × [y0, y1)`` in the result's pixels (top row first) and its
    colour there, ``pixels`` (y1 − y0, x1 − x0, 4) float32. Hull shells are in it; anti-aliasing and
    outlines, full-frame passes that come after shading, are not (the final image differs from the tile at
    edge and line pixels only)."""

    x0: int
    y0: int
    x1: int
    y1: int
    pixels: np.ndarray


@dataclass
class PartialImage:
    """The tiles finished so far, pasted into a frame: ``image`` (H, W, 4) float32, top row first, zero
    (transparent black) where no tile has finished yet."""

    image: np.ndarray
    tiles_done: int = 0
    tiles_total: int = 0
    # [y0, y1) × [x0, x1) of the tiles of the last hand-over (the part of ``image`` that just changed).
    changed: tuple[int, int, int, int] = (0, 0, 0, 0)

    def add(self, tiles: list[Tile], total: int) -> None:
        for t in tiles:
            self.image[t.y0 : t.y1, t.x0 : t.x1] = t.pixels
        self.tiles_done += len(tiles)
        self.tiles_total = total
        self.changed = (
            min(t.y0 for t in tiles),
            max(t.y1 for t in tiles),
            min(t.x0 for t in tiles),
            max(t.x1 for t in tiles),
        )


def render(
    scene: _core.Scene,
    settings: _core.RenderSettings | None = None,
    progress: Callable[[float], object] | None = None,
    cancel: Callable[[], bool] | None = None,
    tiles: Callable[[list[Tile], PartialImage], object] | None = None,
    tile_interval: float = 0.1,
) -> RenderResult:
    """Renders the scene's camera view. The GIL is released while the core works; ``progress`` and
    ``cancel`` are called now and then on this thread; a cancel raises :class:`celbound.CancelledError`.

    ``tiles`` (optional) is called on this thread as shading finishes tiles, at most once per
    ``tile_interval`` seconds while it runs and once more at its end, with the newly finished tiles (each
    tile of the result exactly once over a render) and the :class:`PartialImage` they were pasted into.
    The final image is the same with or without it. With ``tiles``, a cancel keeps what was shaded: the
    :class:`celbound.CancelledError` raised carries the partial image as ``error.partial`` (every tile
    finished before the render stopped; None when none had)."""
    if settings is None:
        settings = _core.RenderSettings()
    if tiles is None:
        image, passes, stats = _core._render(scene, settings, progress, cancel)
        return RenderResult(image=image, passes=dict(passes), stats=dict(stats))
    partial: PartialImage | None = None
    region = settings.region  # as the render takes them: a change from a callback applies to the next one
    w, h = (
        (settings.width, settings.height)
        if region is None
        else (region[2] - region[0], region[3] - region[1])
    )

    def receive(batch: list[tuple], total: int) -> None:
        nonlocal partial
        if partial is None:
            partial = PartialImage(np.zeros((h, w, 4), dtype=np.float32))
        finished = [Tile(*t) for t in batch]
        partial.add(finished, total)
        tiles(finished, partial)

    try:
        image, passes, stats = _core._render(scene, settings, progress, cancel, receive, tile_interval)
    except _core.CancelledError as error:
        error.partial = partial
        raise
    return RenderResult(image=image, passes=dict(passes), stats=dict(stats))
