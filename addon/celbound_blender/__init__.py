"""Celbound for Blender: a toon (cel-shading) render engine over the ``celbound`` core.

Installed either as a Blender 4.2+ extension (``blender_manifest.toml``; the core comes as a wheel) or as a
legacy add-on (``bl_info``; the zip carries the core package in ``lib/``). See README.md.
"""

from __future__ import annotations

import os
import sys

bl_info = {
    "name": "Celbound",
    "author": "Celbound developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > Render Engine > Celbound",
    "description": "Toon (cel-shading) render engine with banded lighting, outlines and spatial pruning",
    "category": "Render",
}


def _make_core_importable() -> None:
    """The legacy zip vendors the ``celbound`` package (with its compiled ``_core``) in ``lib/``."""
    vendored = os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib")
    if os.path.isdir(vendored) and vendored not in sys.path:
        sys.path.insert(0, vendored)


_make_core_importable()

from . import engine, properties, ui  # noqa: E402


def register() -> None:
    properties.register()
    engine.register()
    ui.register()


def unregister() -> None:
    ui.unregister()
    engine.unregister()
    properties.unregister()
