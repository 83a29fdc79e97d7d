"""World: the Background node's colour (an Environment Texture's mean) and strength (or ``world.color``), and
transparent film. A linked colour or strength counts by its chain's value where that folds to a constant
(RGB, Value, Math, ... nodes: :func:`.color_nodes.constant_of`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import compat
from . import colorspace
from .color_nodes import constant_of, socket_value
from .description import WorldData
from .material import Textures, image_pixels, nonnegative
from .node_tree import surface_shaders


def export_world(scene: Any, textures: Textures | None = None) -> WorldData:
    """``textures``: an image's pixels (the sync's :meth:`.ids.IdMap.texture`, which reads an image again only
    when it changed)."""
    transparent = bool(scene.render.film_transparent)
    world = scene.world
    if world is None:
        return WorldData(color=(0.0, 0.0, 0.0), strength=1.0, transparent=transparent)
    tree = compat.world_node_tree(world)
    notes = [VOLUME_NOTE] if tree is not None and _has_volume(tree) else []
    if tree is not None:
        background, reached, black = _background_node(tree)
        notes += reached
        if black:
            return WorldData(
                color=(0.0, 0.0, 0.0), strength=1.0, transparent=transparent, warning=_warning(world, notes)
            )
        if background is not None:  # else a node group: the world's colour below
            color = background.inputs["Color"]
            strength = background.inputs["Strength"]
            mean = _environment_mean(color, textures or image_pixels)
            folded = {s.name: constant_of(s) if s.is_linked else None for s in (color, strength)}
            values = {s.name: socket_value(s, folded[s.name]) for s in (color, strength)}
            linked = [
                s
                for s in (color, strength)
                if s.is_linked and not (s is color and mean is not None) and folded[s.name] is None
            ]
            sources = ", ".join(f"{s.name} from {s.links[0].from_node.name!r}" for s in linked)
            if mean is not None:
                notes.append(
                    f"its Environment Texture renders as the image's mean colour over the sphere "
                    f"({mean[0]:.3f}, {mean[1]:.3f}, {mean[2]:.3f}), as ambient light and as a flat background"
                )
                image = color.links[0].from_node.image
                problem = None if image.is_float else colorspace.note(image.colorspace_settings.name)
                if problem is not None:
                    notes.append(f"image {image.name!r}: {problem}")
            if sources:
                notes.append(
                    f"the Background's {sources} is not followed (textures and other nodes are not rendered); its "
                    f"own value ({_describe(values['Color'], values['Strength'])}) is the ambient light and background"
                )
            color_value = mean if mean is not None else tuple(float(c) for c in values["Color"][:3])
            strength_value = float(values["Strength"][0])
            if nonnegative((*color_value, strength_value)) != (*color_value, strength_value):
                notes.append(
                    f"its colour {color_value} or strength {strength_value!r} is not finite and non-negative: 0 there"
                )
                *color_value, strength_value = nonnegative((*color_value, strength_value))
            return WorldData(
                color=tuple(color_value),
                strength=strength_value,
                transparent=transparent,
                warning=_warning(world, notes),
            )
    color = tuple(world.color)[:3]
    if nonnegative(color) != color:
        notes.append(f"its colour {color} is not finite and non-negative: 0 there")
    return WorldData(
        color=nonnegative(color), strength=1.0, transparent=transparent, warning=_warning(world, notes)
    )


def _warning(world: Any, notes: list[str]) -> str | None:
    """The report's line for the world's notes, or None without any."""
    return f"world {world.name!r}: " + "; ".join(notes) if notes else None


# A World Output's Volume (fog over the whole scene, a Principled Volume or Volume Scatter).
VOLUME_NOTE = "its Volume (fog over the scene) is not rendered"


def _has_volume(tree: Any) -> bool:
    """Whether the active World Output has something in Volume."""
    return any(
        node.type == "OUTPUT_WORLD"
        and getattr(node, "is_active_output", True)
        and (volume := node.inputs.get("Volume")) is not None
        and volume.is_linked
        for node in tree.nodes
    )


def _environment_mean(color: Any, textures: Textures) -> tuple[float, float, float] | None:
    """The mean radiance over the sphere of an equirectangular Environment Texture feeding the Background's
    Color (each row weighted by the solid angle it covers, the cosine of its latitude), or None where the
    colour comes from anything else: a toon world is one colour, and that is the one whose ambient light
    matches the image's on average."""
    if not color.is_linked:
        return None
    node = color.links[0].from_node
    if (
        node.type != "TEX_ENVIRONMENT"
        or node.image is None
        or getattr(node, "projection", "EQUIRECTANGULAR") != "EQUIRECTANGULAR"
    ):
        return None
    found = textures(node.image, node.image_user)
    if found is None:
        return None
    pixels = found[0][..., :3].astype(np.float64)  # top row first: latitude +90° down to -90°
    rows = pixels.shape[0]
    latitude = 0.5 * np.pi - np.pi * (np.arange(rows) + 0.5) / rows
    weights = np.cos(latitude)
    mean = (pixels.mean(axis=1) * weights[:, None]).sum(axis=0) / weights.sum()
    return tuple(float(c) for c in mean)  # type: ignore[return-value]


def _describe(color: np.ndarray, strength: np.ndarray) -> str:
    r, g, b = color[:3]
    return f"colour ({r:.2f}, {g:.2f}, {b:.2f}), strength {float(strength[0]):.2f}"


def _background_node(tree: Any) -> tuple[Any, list[str], bool]:
    """The Background (or Emission: Cycles lights a world with either) that the active World Output's
    Surface reaches through Reroutes and Mix and Add Shaders (:func:`.node_tree.surface_shaders`), the
    report's notes on it, and whether the world is black. Where the Surface reaches several, the one of the
    largest weight is used and the notes say so; (None, [why], True) where it is unlinked or reaches none:
    the world is black and lights nothing, as in Cycles; (None, [why], False) where it reaches only node
    groups, which are not followed (the world's viewport colour is used)."""
    outputs = [n for n in tree.nodes if n.type == "OUTPUT_WORLD"]
    outputs.sort(key=lambda n: not getattr(n, "is_active_output", False))  # the active one, as Cycles
    surface = outputs[0].inputs.get("Surface") if outputs else None
    if surface is None:
        return None, ["it has no World Output: black, as in Cycles"], True
    shaders = list(surface_shaders(surface)) if surface.is_linked else []
    lit = [(n, w) for n, w in shaders if n.type in ("BACKGROUND", "EMISSION") and not n.mute]
    groups = [n for n, _ in shaders if n.type == "GROUP"]
    if not lit and groups:
        names = ", ".join(repr(getattr(g.node_tree, "name", g.name)) for g in groups)
        note = f"the node group in its World Output's Surface ({names}) is not followed (the world's viewport colour is used)"
        return None, [note], False
    if not lit:
        return None, ["nothing that emits reaches its World Output's Surface: black, as in Cycles"], True
    best = max(lit, key=lambda nw: nw[1])[0]  # max keeps the first of a tie
    if len(shaders) == 1:
        return best, [], False
    names = ", ".join(repr(n.name) for n, _ in shaders[:5]) + (" …" if len(shaders) > 5 else "")
    return (
        best,
        [f"its Surface mixes shaders ({names}); Celbound takes one world colour, {best.name!r}"],
        False,
    )
