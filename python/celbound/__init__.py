"""Celbound: a toon (cel-shading) renderer with branch-and-bound spatial pruning.

The renderer is the C++ core ``celbound._core``; this package adds the Python-side conveniences
(light and camera parameters from Blender-style matrices, the result type, PNG output).
"""

from __future__ import annotations

from ._core import CancelledError, RenderSettings, material_defaults, pruning_suspended_reason
from .image import linear_to_srgb, write_png
from .render import PartialImage, RenderResult, Tile, render
from .scene import Scene

__all__ = [
    "CancelledError",
    "PartialImage",
    "RenderResult",
    "RenderSettings",
    "Scene",
    "Tile",
    "linear_to_srgb",
    "material_defaults",
    "pruning_suspended_reason",
    "render",
    "write_png",
]
__version__ = "0.1.0"
