"""Drawing a panel without a window: a stand-in for ``UILayout`` that records the properties a panel's
``draw_header`` and ``draw`` show (and checks that each exists on its data). No bpy import: it serves the bpy
wheel's tests and scripts run by Debian's ``blender`` alike."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any


class Recorder:
    def __init__(self, log: list[str]) -> None:
        object.__setattr__(self, "log", log)

    def __setattr__(self, name: str, value: Any) -> None:
        pass  # use_property_split, active, enabled, ...

    def prop(self, data: Any, name: str, **_kw: Any) -> None:
        if name not in data.bl_rna.properties:
            raise AssertionError(f"{data!r} has no property {name!r}")
        self.log.append(name)

    def row(self, **_kw: Any) -> "Recorder":
        return Recorder(self.log)

    column = box = split = row

    def label(self, **kw: Any) -> None:
        self.log.append("label:" + kw.get("text", ""))

    def separator(self, **_kw: Any) -> None:
        pass


class PanelSelf:
    """``self`` for a panel's draw methods: a recording layout, and the panel class's attributes."""

    def __init__(self, panel: type, log: list[str]) -> None:
        self.panel = panel
        self.layout = Recorder(log)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.panel, name)


def drawn(panel: type, **context: Any) -> list[str] | None:
    """The property names ``panel`` draws in ``context`` (keywords: engine, scene, material, ...), or None
    when its ``poll`` refuses the context."""
    ctx = SimpleNamespace(**context)
    if not panel.poll(ctx):
        return None
    log: list[str] = []
    if hasattr(panel, "draw_header"):
        panel.draw_header(PanelSelf(panel, log), ctx)
    panel.draw(PanelSelf(panel, log), ctx)
    return log
