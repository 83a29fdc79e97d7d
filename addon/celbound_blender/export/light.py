"""Lights: the four Blender types in Blender's units, placed by their world matrix (they shine down -Z).

Units as Cycles: sun ``energy`` is strength (W/m²) and ``angle`` its angular diameter; point, spot and area
``energy`` is power (W); point/spot ``shadow_soft_size`` is the radius; spot ``spot_size`` is the full cone
angle; area ``size``/``size_y`` are scaled by the object's scale, like Blender does, and a spot's cone follows
it (elliptical under a non-uniform scale, as Cycles from 3.5 on: ``compat.spot_scale``). ``use_shadow`` off:
nothing shadows the light. A light node tree's Emission nodes multiply power and colour (Cycles; without one
it emits nothing), as 4.5's *Temperature* multiplies the colour; 4.x's *Normalize* off multiplies the power by
the light's size.
``spread`` (area lights) is not followed: the export reports a spread under 180°."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import compat
from .color_math import REC709_LUMINANCE
from .color_nodes import constant_of, socket_value
from .description import ExportError, LightData
from .node_tree import feeding_node, surface_shaders

FLOAT_MAX = float(np.finfo(np.float32).max)  # the core's lights are float


def _light_surface(light: Any) -> Any:
    """The Surface socket of the light's active Light Output when the light uses nodes
    (``light.use_nodes``), linked or not; None without nodes or without a Light Output."""
    tree = getattr(light, "node_tree", None)
    if not getattr(light, "use_nodes", False) or tree is None:
        return None
    outputs = [n for n in tree.nodes if n.type == "OUTPUT_LIGHT"]
    outputs.sort(key=lambda n: not getattr(n, "is_active_output", False))  # the active one, as Cycles
    return outputs[0].inputs.get("Surface") if outputs else None


def _reached(surface: Any) -> tuple[list[tuple[Any, float]], list[Any]]:
    """What a linked Surface reaches through Mix and Add Shaders (:func:`.node_tree.surface_shaders`): its
    Emission nodes, each with its weight (other shaders emit nothing from a light, Cycles), and its node
    groups (not followed: the light keeps its own power and colour there)."""
    shaders = list(surface_shaders(surface))
    return [(n, w) for n, w in shaders if n.type == "EMISSION"], [n for n, _ in shaders if n.type == "GROUP"]


def node_emission(light: Any) -> tuple[float, tuple[float, float, float]]:
    """(strength, colour) that the light's node tree multiplies its power and colour by (Cycles), when it
    uses nodes (``light.use_nodes``), else (1, white): an Emission node's Strength and Color, the weighted
    sum of those reached through Mix and Add Shaders, or nothing (0) where the Light Output's Surface is
    unlinked or reaches no Emission node. A linked input counts by its chain's value where that is a
    constant (RGB, Value, Math, ... nodes), else by its own unlinked value (:func:`node_notes` reports it)."""
    surface = _light_surface(light)
    if surface is None:
        return 1.0, (1.0, 1.0, 1.0)
    if not surface.is_linked:
        return 0.0, (1.0, 1.0, 1.0)
    emissions, groups = _reached(surface)
    if groups:  # not followed (node_notes says so): the light as without nodes
        return 1.0, (1.0, 1.0, 1.0)
    node = feeding_node(surface)
    if node is not None and node.type == "EMISSION":  # the default tree: its values as they are
        color = tuple(float(c) for c in socket_value(node.inputs["Color"])[:3])
        return float(socket_value(node.inputs["Strength"])[0]), color  # type: ignore[return-value]
    total = np.zeros(3)
    for emission, weight in emissions:
        strength = float(socket_value(emission.inputs["Strength"])[0])
        total += weight * strength * socket_value(emission.inputs["Color"])[:3]
    peak = float(total.max())
    if not peak > 0.0:
        return 0.0, (1.0, 1.0, 1.0)
    return peak, tuple(float(c) / peak for c in total)  # type: ignore[return-value]


def node_notes(light: Any) -> list[str]:
    """What of the light's node tree :func:`node_emission` does not follow, for the render's report: an
    unlinked Light Output (it emits nothing), a tree reaching no Emission node, and an Emission input linked
    to nodes that do not fold to a constant (a texture, a Blackbody, ...; its own value is used)."""
    surface = _light_surface(light)
    if surface is None:
        return []
    if not surface.is_linked:
        return ["nothing is linked to its Light Output's Surface: it emits nothing, as in Cycles"]
    emissions, groups = _reached(surface)
    if groups:
        names = ", ".join(repr(getattr(g.node_tree, "name", g.name)) for g in groups)
        return [
            f"its node group{'s' if len(groups) > 1 else ''} {names} in the Light Output's Surface "
            "is not followed (the light's own power and colour are used)"
        ]
    if not emissions:
        return ["its Light Output reaches no Emission node: it emits nothing, as in Cycles"]
    notes = []
    for emission, _ in emissions:
        for name in ("Color", "Strength"):
            socket = emission.inputs[name]
            if socket.is_linked and constant_of(socket) is None:
                source = socket.links[0].from_node.name
                notes.append(
                    f"its {emission.name!r} {name} from {source!r} is not followed (its own value is used)"
                )
    return notes


def unnormalized_factor(data: LightData) -> float:
    """What 4.x's *Normalize* off multiplies a light's power by, as Cycles does (measured against Cycles 4.5
    on a diffuse plane), from the exported light's sizes: the area of an area light's shape (its scaled
    size), 4 π r² for a point or spot of radius r, π sin²(angle / 2) for a sun; a light of zero size keeps
    its power (4× for a point or spot)."""
    p = data.params
    if data.type == "area":
        area = float(p["size"]) * float(p["size_y"])
        return area * math.pi / 4.0 if p["shape"] in ("disk", "ellipse") else area
    if data.type in ("point", "spot"):
        r = float(p["radius"])
        return 4.0 * (math.pi * r * r if r > 0.0 else 1.0)
    s = math.sin(0.5 * float(p["angle"]))  # sun
    return math.pi * s * s if s > 0.0 else 1.0


def export_light(light: Any, transform: np.ndarray) -> LightData:
    """The light as the core takes it. Raises ExportError for a light the core cannot render: a negative or
    non-finite power (EEVEE and Cycles subtract a negative light's; Celbound's bands and bounds count light
    that adds), the caller skips it with a warning."""
    kind = str(light.type)
    strength, tint = node_emission(light)
    color = compat.light_color(light)
    power = compat.light_power(light)
    if not np.isfinite(power) or power < 0.0:
        raise ExportError(f"its power {power:g} is negative or not finite (Celbound's lights only add light)")
    if not np.all(np.isfinite(color)) or not np.all(np.isfinite(tint)) or not np.isfinite(strength):
        raise ExportError("its colour or its Emission node's is not finite")
    if strength < 0.0:  # its power times the node's: negative as well
        raise ExportError(
            f"its Emission node's strength {strength:g} is negative (Celbound's lights only add light)"
        )
    if not np.all(np.isfinite(transform)):
        raise ExportError("its transform is not finite")
    if not np.any(np.asarray(transform[:3, 2], dtype=np.float32) != 0.0):  # scaled to 0 along its Z
        if kind in ("SUN", "AREA"):  # it shines along no direction: Cycles' emits nothing
            raise ExportError(
                "its object's scale is zero along Z (it shines along no direction: nothing, as in Cycles)"
            )
        if kind == "POINT":  # a point light has no direction: it lights as unscaled (Cycles)
            transform = np.array(transform, dtype=np.float64)
            transform[:3, 2] = (0.0, 0.0, 1.0)
    data = LightData(
        type=kind.lower(),
        transform=transform,
        energy=power * strength,
        color=tuple(max(0.0, c * t) for c, t in zip(color, tint)),  # type: ignore[arg-type]
        cast_shadows=compat.light_casts_shadows(light),
    )
    if kind == "SUN":
        data.params = {"angle": float(light.angle)}
    elif kind == "POINT":
        data.params = {"radius": float(light.shadow_soft_size)}
    elif kind == "SPOT":
        scale = compat.spot_scale(transform)
        if not all(s > 0.0 for s in scale):
            raise ExportError("its object's scale is zero along an axis (its spot cone is undefined)")
        data.params = {
            "radius": float(light.shadow_soft_size),
            "spot_size": float(light.spot_size),
            "spot_blend": float(light.spot_blend),
            "spot_scale": scale,
        }
    elif kind == "AREA":
        sx = float(np.linalg.norm(transform[:3, 0]))
        sy = float(np.linalg.norm(transform[:3, 1]))
        shape = compat.area_shape(light)
        size_y = light.size_y if shape in ("rectangle", "ellipse") else light.size
        size, size_y = float(light.size) * sx, float(size_y) * sy
        if shape in ("square", "disk") and abs(size - size_y) > 1e-6 * max(size, size_y):
            # A non-uniform scale stretches a square into a rectangle and a disk into an ellipse (Cycles).
            shape = "rectangle" if shape == "square" else "ellipse"
        data.params = {"shape": shape, "size": size, "size_y": size_y}
        if not size * size_y > 0.0:  # a light of no area (its size or scale 0) emits nothing, as in Cycles
            data.energy = 0.0
    else:
        raise ExportError(f"its type {kind} is not supported")
    for name, value in data.params.items():
        if name != "shape" and not np.all(np.isfinite(value)):
            raise ExportError(f"its {name.replace('_', ' ')} {value} is not finite")
    if not compat.light_normalized(light):
        data.energy *= unnormalized_factor(data)
    luminance = sum(w * c for w, c in zip(REC709_LUMINANCE, data.color))
    if not max(data.energy, data.energy * luminance) < FLOAT_MAX:  # the core refuses it
        raise ExportError(
            f"its power {data.energy:g} W times its colour's luminance {luminance:g} is beyond float's range"
        )
    return data


def _sheared(transform: np.ndarray) -> bool:
    """Whether the axes of a world matrix are not at right angles (an object rotated inside a non-uniformly
    scaled parent, an ordinary rig)."""
    axes = [np.asarray(transform[:3, k], dtype=np.float64) for k in range(3)]
    lengths = [float(np.linalg.norm(a)) for a in axes]
    if not min(lengths) > 0.0:
        return False
    unit = [a / n for a, n in zip(axes, lengths)]
    return max(abs(float(np.dot(unit[i], unit[j]))) for i, j in ((0, 1), (0, 2), (1, 2))) > 1e-4


def unfollowed(ob: Any, transform: np.ndarray) -> list[str]:
    """What Celbound does not follow of a light object placed by ``transform``, for the render's report: an
    area light's Spread under 180° (it lights the whole half-space), light and shadow linking (4.x: every
    object receives and blocks the light), a sheared spot cone or area shape (taken unsheared: the light's
    axes at right angles); what of its node tree is not followed (:func:`node_notes`)."""
    light = ob.data
    notes = node_notes(light)
    shaped = light.type == "AREA" or (light.type == "SPOT" and compat.SPOT_FOLLOWS_SCALE)
    if shaped and _sheared(transform):
        what = "spot cone" if light.type == "SPOT" else "shape"
        notes.append(
            f"its transform is sheared (rotated inside a non-uniformly scaled parent): its {what} is taken "
            "unsheared, where Cycles shears it"
        )
    if light.type == "AREA" and float(getattr(light, "spread", math.pi)) < math.pi - 1e-6:
        notes.append(f"its Spread {math.degrees(float(light.spread)):.0f}° is not followed (180° is used)")
    linking = getattr(getattr(ob, "original", ob), "light_linking", None)
    if linking is not None:
        if getattr(linking, "receiver_collection", None) is not None:
            notes.append("its light linking is not followed (every object receives it)")
        if getattr(linking, "blocker_collection", None) is not None:
            notes.append("its shadow linking is not followed (every shadow-casting object blocks it)")
    return notes
