"""Image metrics of the benchmark table."""

from __future__ import annotations

import numpy as np

from ..render import RenderResult


def band_islands(result: RenderResult) -> int:
    """Single-pixel band islands: pixels whose band differs from all four neighbours on the same object (the
    salt-and-pepper that a noisy lighting term makes along band edges)."""
    b, o = result.passes["band"], result.passes["object"]
    c, oc = b[1:-1, 1:-1], o[1:-1, 1:-1]
    lonely = oc >= 0
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        nb = b[1 + dy : b.shape[0] - 1 + dy, 1 + dx : b.shape[1] - 1 + dx]
        no = o[1 + dy : o.shape[0] - 1 + dy, 1 + dx : o.shape[1] - 1 + dx]
        lonely &= (nb != c) & (no == oc)
    return int(lonely.sum())


def islands_per_100k(result: RenderResult) -> float:
    """band_islands per 100,000 object pixels."""
    objects = int(np.count_nonzero(result.passes["object"] >= 0))
    return 1e5 * band_islands(result) / max(1, objects)
