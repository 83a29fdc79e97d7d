"""Image metrics of the benchmark table."""

from __future__ import annotations

import numpy as np

from ..render import RenderResult


def island_mask(band: np.ndarray, obj: np.ndarray) -> np.ndarray:
    """Single-pixel band islands as a mask: pixels whose band differs from all four neighbours on the same
    object (the salt-and-pepper that a noisy lighting term makes along band edges). The frame's border row
    and column are never islands."""
    c, oc = band[1:-1, 1:-1], obj[1:-1, 1:-1]
    lonely = oc >= 0
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        nb = band[1 + dy : band.shape[0] - 1 + dy, 1 + dx : band.shape[1] - 1 + dx]
        no = obj[1 + dy : obj.shape[0] - 1 + dy, 1 + dx : obj.shape[1] - 1 + dx]
        lonely &= (nb != c) & (no == oc)
    out = np.zeros(band.shape, bool)
    out[1:-1, 1:-1] = lonely
    return out


def band_islands(result: RenderResult) -> int:
    """The number of single-pixel band islands (island_mask) of a render."""
    return int(island_mask(result.passes["band"], result.passes["object"]).sum())


def islands_per_100k(result: RenderResult) -> float:
    """band_islands per 100,000 object pixels."""
    objects = int(np.count_nonzero(result.passes["object"] >= 0))
    return 1e5 * band_islands(result) / max(1, objects)
