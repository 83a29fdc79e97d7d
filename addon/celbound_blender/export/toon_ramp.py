"""EEVEE's toon set-up (a Color Ramp over a Shader to RGB of a BSDF) as Celbound bands."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import compat
from .color_math import REC709_LUMINANCE
from .node_tree import active_surface, through_reroutes


@dataclass
class ToonRamp:
    """An EEVEE toon set-up (:func:`toon_ramp`) as Celbound bands: lighting thresholds, a colour a band from
    band 0 up, the width of soft edges, what had to be approximated, and the texture that multiplies them."""

    thresholds: list[float]
    colors: list[tuple[float, float, float]]
    softness: float = 0.0
    problem: str | None = None
    image_node: Any = None  # an Image Texture multiplying the ramp's colour (a Multiply mix after it)


def toon_ramp(material: Any) -> ToonRamp | None:
    """The bands of EEVEE's toon set-up, or None where the material is not one: the active output's Surface
    fed by a Color Ramp (directly, or through an Emission shader's Color, its unlinked Strength scaling; the
    ramp's colour may be multiplied by an Image Texture or a colour in a Multiply mix, its factor taken as 1) whose
    Fac is a Shader to RGB's Color (directly or through RGB to BW) of a Diffuse, Principled or Toon BSDF.
    EEVEE's factor is the luminance of that BSDF's shaded colour, its albedo a times Celbound's lighting L
    (irradiance / π: both count the lights, their shadows and the world alike), so a ramp stop at position p
    is the band threshold L = p / a. A Constant ramp's stops are hard band edges, each stop's colour its
    band's; a Linear or Ease ramp's are soft edges midway between stops, as wide as the narrowest gap
    (exact for two stops; approximated, and said so, for more or for Cardinal and B-Spline)."""
    tree = compat.material_node_tree(material)
    surface = active_surface(tree) if tree is not None else None
    if surface is None:
        return None
    link, strength = through_reroutes(surface.links[0]), 1.0
    problems = []
    if link.from_node.type == "EMISSION":
        color, power = link.from_node.inputs["Color"], link.from_node.inputs["Strength"]
        if not color.is_linked:
            return None
        strength = 1.0 if power.is_linked else max(float(power.default_value), 0.0)
        if power.is_linked:
            problems.append("the Emission's linked Strength counts as 1")
        link = through_reroutes(color.links[0])
    tint, image_node = np.ones(3), None
    mixed = compat.multiply_inputs(link.from_node)
    if mixed is not None:  # the ramp's colour times a texture or a colour (the factor taken as 1)
        into_ramp = [
            s for s in mixed if s.is_linked and through_reroutes(s.links[0]).from_node.type == "VALTORGB"
        ]
        if not into_ramp:
            return None
        for sock in mixed:
            if sock is into_ramp[0]:
                continue
            source = through_reroutes(sock.links[0]) if sock.is_linked else None
            if source is None:
                tint *= np.asarray(tuple(sock.default_value)[:3], dtype=np.float64)
            elif (
                source.from_node.type == "TEX_IMAGE"
                and source.from_socket.name == "Color"
                and source.from_node.image
            ):
                image_node = source.from_node
            else:
                problems.append(
                    f"the {source.from_node.type} node multiplying its Color Ramp is not followed"
                )
        link = through_reroutes(into_ramp[0].links[0])
    ramp = link.from_node
    if ramp.type != "VALTORGB" or link.from_socket.name != "Color" or not ramp.inputs["Fac"].is_linked:
        return None
    source = through_reroutes(ramp.inputs["Fac"].links[0])
    if source.from_node.type == "RGBTOBW" and source.from_node.inputs[0].is_linked:
        source = through_reroutes(source.from_node.inputs[0].links[0])
    shader_to_rgb = source.from_node
    if shader_to_rgb.type != "SHADERTORGB" or source.from_socket.name != "Color":
        return None
    shader = shader_to_rgb.inputs["Shader"]
    bsdf = through_reroutes(shader.links[0]).from_node if shader.is_linked else None
    if bsdf is None or bsdf.type not in compat.BSDF_COLOR_SOCKETS:
        return None
    color_socket = bsdf.inputs[compat.BSDF_COLOR_SOCKETS[bsdf.type]]
    albedo = 1.0
    if color_socket.is_linked:
        problems.append(f"the {bsdf.name!r} colour's link is not followed in the bands (white)")
    else:
        albedo = float(
            np.dot(REC709_LUMINANCE, np.asarray(tuple(color_socket.default_value)[:3], dtype=np.float64))
        )
    scale = strength * tint
    stops = sorted(
        (float(e.position), tuple(float(c) * float(k) for c, k in zip(tuple(e.color)[:3], scale)))
        for e in ramp.color_ramp.elements
    )
    colors = [c for _, c in stops]
    if len(stops) == 1:
        return ToonRamp([], colors * 2, 0.0, "; ".join(problems) or None, image_node)
    positions = [p for p, _ in stops]

    def level(p: float) -> float:  # the lighting at which the factor reaches p
        return p / albedo if albedo > 0.0 else 1e30

    interpolation = ramp.color_ramp.interpolation
    if interpolation == "CONSTANT":
        thresholds, softness = [level(p) for p in positions[1:]], 0.0
    else:
        thresholds = [level(0.5 * (a + b)) for a, b in zip(positions, positions[1:])]
        softness = min(level(b) - level(a) for a, b in zip(positions, positions[1:]))
        if len(stops) > 2 or interpolation not in ("LINEAR", "EASE"):
            problems.append(
                f"its {interpolation.lower()} Color Ramp of {len(stops)} stops is approximated by soft band edges"
            )
    return ToonRamp(thresholds, colors, min(softness, 1e30), "; ".join(problems) or None, image_node)
