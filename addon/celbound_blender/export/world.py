"""World: the Background node's colour and strength (or ``world.color``), and transparent film."""

from __future__ import annotations

from typing import Any

from .. import compat
from .description import WorldData


def export_world(scene: Any) -> WorldData:
    transparent = bool(scene.render.film_transparent)
    world = scene.world
    if world is None:
        return WorldData(color=(0.0, 0.0, 0.0), strength=1.0, transparent=transparent)
    tree = compat.world_node_tree(world)
    if tree is not None:
        background = _background_node(tree)
        if background is not None:
            color = background.inputs["Color"]
            strength = background.inputs["Strength"]
            sources = ", ".join(
                f"{s.name} from {s.links[0].from_node.name!r}" for s in (color, strength) if s.is_linked
            )
            warning = None
            if sources:
                warning = (
                    f"world {world.name!r}: the Background's {sources} is not followed (textures and other nodes are "
                    f"not rendered); its own value ({_describe(color, strength)}) is the ambient light and background"
                )
            return WorldData(
                color=tuple(color.default_value)[:3],
                strength=float(strength.default_value),
                transparent=transparent,
                warning=warning,
            )
    return WorldData(color=tuple(world.color)[:3], strength=1.0, transparent=transparent)


def _describe(color: Any, strength: Any) -> str:
    r, g, b = tuple(color.default_value)[:3]
    return f"colour ({r:.2f}, {g:.2f}, {b:.2f}), strength {float(strength.default_value):.2f}"


def _background_node(tree: Any) -> Any:
    """The Background node feeding the active World Output, else the first Background node."""
    for node in tree.nodes:
        if node.type == "OUTPUT_WORLD" and getattr(node, "is_active_output", True):
            surface = node.inputs.get("Surface")
            if surface is not None and surface.is_linked:
                source = surface.links[0].from_node
                if source.type == "BACKGROUND":
                    return source
    return next((n for n in tree.nodes if n.type == "BACKGROUND"), None)
