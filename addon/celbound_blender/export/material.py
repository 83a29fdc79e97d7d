"""Materials: ``material.celbound`` plus the Principled/Diffuse BSDF base colour and its image texture, and
the Principled BSDF's Alpha (a value or an Image Texture's Alpha output) with Blender's blend mode."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import numpy as np

from .. import compat
from .description import ExportError, MaterialData, material_defaults



def default_material() -> MaterialData:
    """The material of slots without one: the core's default colours."""
    return MaterialData(name="(none)", base_color=material_defaults()["base_color"], shade_color=None)

Textures = Callable[[Any], "tuple[np.ndarray, str] | None"]  # an image -> (pixels, key) or None

# What Blender draws for an image without pixels (a missing file): magenta.
MISSING_TEXTURE = (np.array([[[1.0, 0.0, 1.0, 1.0]]], dtype=np.float32), "missing")


class MaterialTable:
    """Blender materials in first-use order; ``index`` gives a material's place in :attr:`materials`.
    ``export``: a material's export (the sync's :meth:`.ids.IdMap.material`, which keeps them across syncs)."""

    def __init__(self, export: Callable[[Any], MaterialData] | None = None) -> None:
        self.materials: list[MaterialData] = []
        self._index: dict[int, int] = {}
        self._exported: dict[int, MaterialData] = {}
        self._export = export or export_material

    def data(self, material: Any) -> MaterialData:
        """The export of a material, without numbering it."""
        key = 0 if material is None else material.as_pointer()
        if key not in self._exported:
            self._exported[key] = default_material() if material is None else self._export(material)
        return self._exported[key]

    def index(self, material: Any) -> int:
        key = 0 if material is None else material.as_pointer()
        if key not in self._index:
            self._index[key] = len(self.materials)
            self.materials.append(self.data(material))
        return self._index[key]


def export_material(material: Any, textures: Textures | None = None) -> MaterialData:
    """``textures``: an image's pixels (the sync's :meth:`.ids.IdMap.texture` keeps them by image)."""
    settings = material.celbound
    ramp = toon_ramp(material)
    if ramp is None:
        node_color, image_node, vertex_color = _bsdf_color(material)
    else:  # the ramp's colours are the bands'; the shaded BSDF's colour only moves its factor
        node_color, image_node, vertex_color = ramp.colors[-1], None, None
    image = image_node.image if image_node is not None else None
    base = tuple(settings.lit_color) if settings.use_custom_lit_color else node_color
    data = MaterialData(
        name=material.name,
        base_color=base,
        shade_color=tuple(settings.shade_color) if settings.use_custom_shade_color else None,
        outline=bool(settings.outline),
        outline_width=float(settings.outline_width),
        outline_color=tuple(settings.outline_color) if settings.use_outline_color else None,
        softness=float(settings.softness),
        specular_size=float(settings.specular_size) if settings.use_specular else 0.0,
        specular_threshold=float(settings.specular_threshold),
        specular_color=tuple(settings.specular_color),
        rim_width=float(settings.rim_width) if settings.use_rim else 0.0,
        rim_color=tuple(settings.rim_color),
        rim_facing_light=bool(settings.rim_facing_light),
        emission_color=tuple(settings.emission_color),
        emission_strength=float(settings.emission_strength),
        receives_shadows=bool(settings.receives_shadows),
        hull=bool(settings.hull),
        hull_width=float(settings.hull_width),
        hull_width_pixels=settings.hull_width_unit == "PIXELS",
        hull_color=tuple(settings.hull_color),
    )
    if ramp is not None:
        _set_toon_ramp(data, ramp, settings)
    elif data.emission_strength <= 0.0:  # the panel's emission is off: the node tree's, if any
        emitted, has_bsdf = node_emission(material)
        if emitted is not None:
            data.emission_color, data.emission_strength = emitted, 1.0
            if not has_bsdf:  # an Emission shader alone: the surface is its glow, not a lit band
                data.base_color, data.shade_color = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if settings.band_mode == "COUNT":
        data.bands = int(settings.bands)
    elif settings.band_mode == "THRESHOLDS":
        data.thresholds = parse_thresholds(settings.thresholds, material.name)
    if image is not None and settings.use_texture:
        texture = (textures or image_pixels)(image)
        if texture is None:
            texture = MISSING_TEXTURE
            _warn(data, f"image {image.name!r} has no pixels (a missing file?): drawn magenta, as Blender does")
        elif getattr(image, "source", "FILE") == "TILED":
            _warn(data, f"image {image.name!r} is a UDIM image: only its first tile is used")
        data.texture, data.texture_key = texture
        data.texture_interpolation, data.texture_extension = texture_sampling(image_node)
        _set_coordinates(data, image_node)
    data.vertex_color = vertex_color
    export_alpha(material, data, image_node if image is not None and settings.use_texture else None)
    return data


@dataclass
class ToonRamp:
    """An EEVEE toon set-up (:func:`toon_ramp`) as Celbound bands: lighting thresholds, a colour a band from
    band 0 up, the width of soft edges, and what had to be approximated."""

    thresholds: list[float]
    colors: list[tuple[float, float, float]]
    softness: float = 0.0
    problem: str | None = None


# Blender's scene-linear luminance (Rec. 709): a colour plugged into a factor socket becomes this grey.
_LUMINANCE = (0.2126, 0.7152, 0.0722)


def toon_ramp(material: Any) -> ToonRamp | None:
    """The bands of EEVEE's toon set-up, or None where the material is not one: the active output's Surface
    fed by a Color Ramp (directly, or through an Emission shader's Color, its unlinked Strength scaling) whose
    Fac is a Shader to RGB's Color (directly or through RGB to BW) of a Diffuse, Principled or Toon BSDF.
    EEVEE's factor is the luminance of that BSDF's shaded colour, its albedo a times Celbound's lighting L
    (irradiance / π: both count the lights, their shadows and the world alike), so a ramp stop at position p
    is the band threshold L = p / a. A Constant ramp's stops are hard band edges, each stop's colour its
    band's; a Linear or Ease ramp's are soft edges midway between stops, as wide as the narrowest gap
    (exact for two stops; approximated, and said so, for more or for Cardinal and B-Spline)."""
    tree = compat.material_node_tree(material)
    outputs = _material_outputs(tree) if tree is not None else []
    surface = outputs[0].inputs.get("Surface") if outputs else None
    if surface is None or not surface.is_linked:
        return None
    link, strength = _through_reroutes(surface.links[0]), 1.0
    problems = []
    if link.from_node.type == "EMISSION":
        color, power = link.from_node.inputs["Color"], link.from_node.inputs["Strength"]
        if not color.is_linked:
            return None
        strength = 1.0 if power.is_linked else max(float(power.default_value), 0.0)
        if power.is_linked:
            problems.append("the Emission's linked Strength counts as 1")
        link = _through_reroutes(color.links[0])
    ramp = link.from_node
    if ramp.type != "VALTORGB" or link.from_socket.name != "Color" or not ramp.inputs["Fac"].is_linked:
        return None
    source = _through_reroutes(ramp.inputs["Fac"].links[0])
    if source.from_node.type == "RGBTOBW" and source.from_node.inputs[0].is_linked:
        source = _through_reroutes(source.from_node.inputs[0].links[0])
    shader_to_rgb = source.from_node
    if shader_to_rgb.type != "SHADERTORGB" or source.from_socket.name != "Color":
        return None
    shader = shader_to_rgb.inputs["Shader"]
    bsdf = _through_reroutes(shader.links[0]).from_node if shader.is_linked else None
    if bsdf is None or bsdf.type not in compat.BSDF_COLOR_SOCKETS:
        return None
    color_socket = bsdf.inputs[compat.BSDF_COLOR_SOCKETS[bsdf.type]]
    albedo = 1.0
    if color_socket.is_linked:
        problems.append(f"the {bsdf.name!r} colour's link is not followed in the bands (white)")
    else:
        albedo = float(np.dot(_LUMINANCE, np.asarray(tuple(color_socket.default_value)[:3], dtype=np.float64)))
    stops = sorted((float(e.position), tuple(float(c) * strength for c in tuple(e.color)[:3])) for e in ramp.color_ramp.elements)
    colors = [c for _, c in stops]
    if len(stops) == 1:
        return ToonRamp([], colors * 2, 0.0, "; ".join(problems) or None)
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
            problems.append(f"its {interpolation.lower()} Color Ramp of {len(stops)} stops is approximated by soft band edges")
    return ToonRamp(thresholds, colors, min(softness, 1e30), "; ".join(problems) or None)


def _through_reroutes(link: Any) -> Any:
    """The link that feeds a chain of Reroute nodes (at most 16)."""
    for _ in range(16):
        node = link.from_node
        if node.type != "REROUTE" or not node.inputs[0].is_linked:
            break
        link = node.inputs[0].links[0]
    return link


def _set_toon_ramp(data: MaterialData, ramp: ToonRamp, settings: Any) -> None:
    """The ramp's bands into data where the material's Celbound panel leaves them to the node tree (Bands:
    Scene; no custom colours; Softness 0)."""
    if settings.band_mode == "SCENE" and ramp.thresholds:
        data.thresholds = ramp.thresholds
    if data.softness == 0.0:
        data.softness = ramp.softness
    if not settings.use_custom_shade_color:
        data.shade_color = ramp.colors[0]
    if not settings.use_custom_lit_color and not settings.use_custom_shade_color and len(ramp.colors) > 2:
        data.band_colors = ramp.colors
    if ramp.problem is not None:
        _warn(data, ramp.problem)


def _warn(data: MaterialData, problem: str) -> None:
    """Adds what the export had to change or leave out to the material's warning (one line, its name once)."""
    data.warning = f"material {data.name!r}: {problem}" if data.warning is None else f"{data.warning}; {problem}"


def _set_coordinates(data: MaterialData, image_node: Any) -> None:
    """The texture's coordinates (:func:`texture_coordinates`) into data, and what was not followed into its
    warning."""
    data.texture_transform, data.uv_map, problem = texture_coordinates(image_node)
    if problem is not None:
        _warn(data, problem)


Affine = "tuple[tuple[float, float, float], tuple[float, float, float]]"


def texture_coordinates(image_node: Any) -> tuple[Affine | None, str | None, str | None]:
    """Where an Image Texture node reads its image: (the 2 x 3 affine map of (u, v, 1) that Mapping nodes
    between it and the UV map make, None for none; the UV map named by a UV Map node, None for the mesh's
    render UV map; what was not followed, or None). Followed: an unlinked Vector (the render UV map), UV Map
    nodes, a Texture Coordinate node's UV output and chains of Mapping nodes (Point, Texture and Vector, with
    unlinked Location, Rotation and Scale), as Blender evaluates them with the UV's z = 0 and the image's
    flat projection reading x and y. Anything else (other coordinates, vector math, a linked Mapping input,
    Normal mapping, a non-flat projection) reads the render UV map as it is, and is named."""
    affine = np.eye(3)  # acting on (u, v, 0) lifted to 3D: rows x, y, z; the offset kept apart
    offset = np.zeros(3)
    if getattr(image_node, "projection", "FLAT") != "FLAT":
        return None, None, f"the image's {image_node.projection.lower()} projection is not followed (flat, on the UV map)"
    socket = image_node.inputs.get("Vector")
    for _ in range(16):
        if socket is None or not socket.is_linked:
            break
        link = socket.links[0]
        node = link.from_node
        if node.type == "UVMAP":
            return _as_affine(affine, offset), str(node.uv_map) or None, None
        if node.type == "TEX_COORD" and link.from_socket.name == "UV":
            return _as_affine(affine, offset), None, None
        if node.type == "REROUTE":
            socket = node.inputs[0]
            continue
        if node.type != "MAPPING":
            return None, None, f"its image's Vector comes from a {node.type} node, which is not followed (the UV map is used)"
        step = _mapping_affine(node)
        if step is None:
            return None, None, "a Mapping node with a linked input or Normal type is not followed (the UV map is used)"
        matrix, shift = step
        affine, offset = affine @ matrix, affine @ shift + offset
        socket = node.inputs.get("Vector")
        if socket is not None and not socket.is_linked:  # a Mapping of the zero vector, as Blender reads it
            return _as_affine(np.zeros((3, 3)), offset), None, None
    else:
        return None, None, "a chain of more than 16 nodes before its image is not followed (the UV map is used)"
    return _as_affine(affine, offset), None, None


def _mapping_affine(node: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """A Mapping node as (M, t), out = M·in + t (Blender's node_shader_mapping: Point R·(S∘v) + L; Texture
    (Rᵀ·(v − L)) ⊘ S, a zero scale giving 0; Vector R·(S∘v); the rotation Euler XYZ), or None where it cannot
    be followed."""
    kind = getattr(node, "vector_type", "POINT")
    names = ("Location", "Rotation", "Scale")
    sockets = [node.inputs.get(n) for n in names]
    if kind == "NORMAL" or any(s is not None and s.is_linked for s in sockets):
        return None
    location, rotation, scale = (
        np.zeros(3) if s is None else np.asarray(tuple(s.default_value), dtype=np.float64) for s in sockets
    )
    if sockets[2] is None:
        scale = np.ones(3)
    rx, ry, rz = rotation
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    r = (
        np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
        @ np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
        @ np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    )
    if kind == "TEXTURE":
        inverse_scale = np.divide(1.0, scale, out=np.zeros(3), where=scale != 0.0)
        m = inverse_scale[:, None] * r.T
        return m, -(m @ location)
    m = r * scale[None, :]
    return m, (location if kind == "POINT" else np.zeros(3))


def _as_affine(affine: np.ndarray, offset: np.ndarray) -> Affine | None:
    """The (u, v, 1) → (x, y) part of out = affine·(u, v, 0) + offset, or None for the identity."""
    rows = tuple(tuple(float(x) for x in (affine[i, 0], affine[i, 1], offset[i])) for i in range(2))
    return None if rows == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)) else rows  # type: ignore[return-value]


def export_alpha(material: Any, data: MaterialData, color_node: Any) -> None:
    """Sets data's alpha, alpha mode and threshold from the Principled BSDF's Alpha input and the material's
    blend mode (compat.material_alpha_mode): Opaque, Clip and Blend as they are; Hashed, and 4.2+ Dithered
    with an alpha that is not 0 or 1 everywhere, as Blend (their converged look). The texture carries the alpha: the Base Color image's own when
    Alpha is linked to that image's Alpha output, an Alpha-only texture (white RGB) when Base Color has no
    image, else none (the texture's alpha set to 1). A linked Alpha the export does not follow counts as 1."""
    tree = compat.material_node_tree(material)
    bsdf = _surface_bsdf(tree) if tree is not None else None
    socket = bsdf.inputs.get("Alpha") if bsdf is not None else None
    alpha, alpha_node, problems = 1.0, None, []
    if socket is not None and socket.is_linked:
        link = socket.links[0]
        node = link.from_node
        if node.type == "TEX_IMAGE" and link.from_socket.name == "Alpha" and node.image is not None:
            alpha_node = node
        else:
            problems.append(f"its Alpha comes from a {node.type} node, which is not followed (alpha 1)")
    elif socket is not None:
        alpha = float(socket.default_value)
    if not math.isfinite(alpha) or not 0.0 <= alpha <= 1.0:
        problems.append(f"alpha {alpha!r} is not in [0, 1] (taken as {1.0 if not math.isfinite(alpha) else min(1.0, max(0.0, alpha))})")
        alpha = 1.0 if not math.isfinite(alpha) else min(1.0, max(0.0, alpha))
    mode, threshold = compat.material_alpha_mode(material)
    if not math.isfinite(threshold) or not 0.0 <= threshold <= 1.0:
        problems.append(f"alpha threshold {threshold!r} is not in [0, 1] (0.5 used)")
        threshold = 0.5
    if alpha_node is not None and color_node is not None and alpha_node.image != color_node.image:
        problems.append("its Alpha and Base Color use different images (the Base Color image's alpha is used)")
        alpha_node = color_node
    if alpha_node is not None and data.texture is None:
        texture = image_pixels(alpha_node.image)
        if texture is not None:
            rgba = texture[0].copy()
            rgba[..., :3] = 1.0
            data.texture, data.texture_key = rgba, texture[1] + ":alpha"
            data.texture_interpolation, data.texture_extension = texture_sampling(alpha_node)
            _set_coordinates(data, alpha_node)
    if alpha_node is None and data.texture is not None and np.any(data.texture[..., 3] != 1.0):
        rgba = data.texture.copy()
        rgba[..., 3] = 1.0
        data.texture, data.texture_key = rgba, data.texture_key + ":rgb"
    has_texture_alpha = data.texture is not None and bool(np.any(data.texture[..., 3] != 1.0))
    if alpha >= 1.0 and not has_texture_alpha:
        mode = "opaque"  # nothing to let through: the fast path
    elif mode == "dithered":  # 4.2+: clip where alpha is binary, else what dithering converges to
        binary = alpha in (0.0, 1.0) and (not has_texture_alpha or bool(np.all(np.isin(data.texture[..., 3], (0.0, 1.0)))))
        mode, threshold = ("clip", 0.5) if binary else ("blend", threshold)
    elif mode == "hashed":
        # EEVEE's hashed (and 4.2+ dithered) transparency converges over its samples to the blended look,
        # which Cycles renders too; one sample a pixel of the core's hashed mode would leave noise, and a line
        # around every hole of it.
        mode = "blend"
    data.alpha, data.alpha_mode, data.alpha_threshold = alpha, mode, threshold
    if problems:
        _warn(data, "; ".join(problems))


def texture_sampling(node: Any) -> tuple[str, str]:
    """The core's (interpolation, extension) for an Image Texture node: Closest stays closest, Linear, Cubic
    and Smart sample bilinearly; Repeat, Extend and Clip as they are, Mirror (3.5+) repeats."""
    interpolation = "closest" if getattr(node, "interpolation", "Linear") == "Closest" else "linear"
    extension = {"EXTEND": "extend", "CLIP": "clip"}.get(getattr(node, "extension", "REPEAT"), "repeat")
    return interpolation, extension


def parse_thresholds(text: str, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError:
        raise ExportError(f"material {name!r}: thresholds must be numbers separated by commas, got {text!r}")
    if not values or any(b <= a for a, b in zip(values, values[1:])):
        raise ExportError(f"material {name!r}: thresholds must be ascending, got {text!r}")
    return values


def _bsdf_color(material: Any) -> tuple[tuple[float, float, float], Any, str | None]:
    """(base colour, linked Image Texture node or None, vertex colour layer or None) of the first BSDF reached
    from the material output, else of any BSDF in the tree, else the viewport colour ``diffuse_color``.

    Base Color may come from an Image Texture, a Color Attribute (legacy Vertex Color) or Attribute node, or a
    MixRGB / Mix (colour) node in Multiply mode over those (its factor taken as 1); the colour returned is then
    the product of the unlinked colours on the way (white when none). The layer is "" for the mesh's default
    (render) colour attribute."""
    tree = compat.material_node_tree(material)
    if tree is not None:
        bsdf = _surface_bsdf(tree)
        if bsdf is not None:
            socket = bsdf.inputs[compat.BSDF_COLOR_SOCKETS[bsdf.type]]
            if socket.is_linked:
                found = _color_sources(socket.links[0].from_node, socket.links[0].from_socket)
                if found is not None:
                    return found
            return tuple(socket.default_value)[:3], None, None
    return tuple(material.diffuse_color)[:3], None, None


def _color_sources(node: Any, out_socket: Any, depth: int = 0) -> tuple[tuple, Any, str | None] | None:
    """(colour factor, image node, vertex colour layer) behind a Base Color link, or None where the chain
    holds a node Celbound does not follow (the socket's own colour is used then)."""
    if depth > 8:
        return None
    kind = node.type
    if kind == "TEX_IMAGE":
        return ((1.0, 1.0, 1.0), node if node.image is not None else None, None)
    if kind == "VERTEX_COLOR":
        return ((1.0, 1.0, 1.0), None, str(getattr(node, "layer_name", "")))
    if kind == "ATTRIBUTE" and getattr(node, "attribute_type", "GEOMETRY") == "GEOMETRY":
        if out_socket is not None and out_socket.name not in ("Color", "Vector"):
            return None
        return ((1.0, 1.0, 1.0), None, str(node.attribute_name))
    inputs = compat.multiply_inputs(node)
    if inputs is None:
        return None
    color = np.ones(3)
    image, layer = None, None
    for sock in inputs:
        if sock.is_linked:
            found = _color_sources(sock.links[0].from_node, sock.links[0].from_socket, depth + 1)
            if found is None:
                return None
            c, im, la = found
            color *= np.asarray(c)
            image = image or im
            layer = layer if la is None else la
        else:
            color *= np.asarray(tuple(sock.default_value)[:3])
    return (tuple(float(x) for x in color), image, layer)


def node_emission(material: Any) -> tuple[tuple[float, float, float] | None, bool]:
    """(the emitted colour × strength of the shaders reached from the material output, or None when nothing
    emits; whether a BSDF is reached too). Emission shaders count their Color × Strength, Principled BSDFs
    their emission (4.x "Emission Color" × "Emission Strength", 3.x "Emission" × "Emission Strength"); Mix
    Shader branches are weighted by an unlinked factor (a linked one counts as 0.5), Add Shader branches
    add. Linked colour or strength inputs count by their unlinked values (a texture is not followed)."""
    tree = compat.material_node_tree(material)
    if tree is None:
        return None, True
    outputs = _material_outputs(tree)
    surface = outputs[0].inputs.get("Surface") if outputs else None
    if surface is None or not surface.is_linked:
        return None, True
    total = np.zeros(3)
    has_bsdf = False
    for node, weight in _surface_shaders(surface):
        if node.type == "EMISSION":
            total += weight * _value(node.inputs["Color"])[:3] * float(_value(node.inputs["Strength"]))
        elif node.type in compat.BSDF_COLOR_SOCKETS:
            has_bsdf = True
            color, strength = compat.principled_emission_sockets(node)
            if color is not None and strength is not None:
                total += weight * _value(color)[:3] * float(_value(strength))
        else:
            has_bsdf = True  # a shader Celbound does not follow: keep the lit bands
    if not np.any(total > 0.0):
        return None, has_bsdf
    return tuple(float(x) for x in total), has_bsdf


def _value(socket: Any) -> np.ndarray:
    return np.atleast_1d(np.asarray(socket.default_value, dtype=np.float64))


def _material_outputs(tree: Any) -> list[Any]:
    """The tree's Material Output nodes, the active one first."""
    outputs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"]
    outputs.sort(key=lambda n: not getattr(n, "is_active_output", False))
    return outputs


def _surface_shaders(surface: Any) -> Iterator[tuple[Any, float]]:
    """The shader nodes that a linked Surface socket reaches through Mix and Add Shaders, each with its
    weight: a Mix Shader's branches are weighted by its unlinked factor (a linked one counts as 0.5), an Add
    Shader's each get its whole weight; Shader 1's branch comes before Shader 2's. At most 16 deep; branches
    of no weight are left out."""
    stack = [(surface.links[0].from_node, 1.0, 0)]
    while stack:
        node, weight, depth = stack.pop()
        if depth > 16 or weight <= 0.0:
            continue
        if node.type == "MIX_SHADER":
            fac = 0.5 if node.inputs[0].is_linked else min(max(float(node.inputs[0].default_value), 0.0), 1.0)
            branches = [(node.inputs[1], 1.0 - fac), (node.inputs[2], fac)]
        elif node.type == "ADD_SHADER":
            branches = [(sock, 1.0) for sock in node.inputs]
        else:
            yield node, weight
            continue
        for sock, w in reversed(branches):  # popped first to last
            if sock.is_linked:
                stack.append((sock.links[0].from_node, weight * w, depth + 1))


def _surface_bsdf(tree: Any) -> Any:
    """The BSDF whose colour the toon shading takes: of those the active output reaches
    (:func:`_surface_shaders`), the one of the largest weight, the first reached on a tie (Shader 1 before
    Shader 2). Else any BSDF."""
    for out in _material_outputs(tree):
        surface = out.inputs.get("Surface")
        if surface is None or not surface.is_linked:
            continue
        best, best_weight = None, 0.0
        for node, weight in _surface_shaders(surface):
            if node.type in compat.BSDF_COLOR_SOCKETS and weight > best_weight:
                best, best_weight = node, weight
        if best is not None:
            return best
    return next((n for n in tree.nodes if n.type in compat.BSDF_COLOR_SOCKETS), None)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)


def image_key(image: Any) -> tuple:
    """What an image's pixels depend on, unsaved edits aside (``is_dirty``): equal keys, equal pixels."""
    w, h = image.size
    return (image.name_full, w, h, image.filepath_raw, image.colorspace_settings.name, image.is_float, bool(image.is_dirty))


def image_pixels(image: Any) -> tuple[np.ndarray, str] | None:
    """(H, W, 4) linear float32, top row first (Blender stores the bottom row first), and a digest."""
    w, h = image.size
    if w == 0 or h == 0 or not image.has_data and not image.pixels:
        return None
    channels = image.channels
    buf = np.empty(w * h * channels, dtype=np.float32)
    image.pixels.foreach_get(buf)
    px = buf.reshape(h, w, channels)[::-1]
    rgba = np.ones((h, w, 4), dtype=np.float32)
    rgba[..., : min(channels, 4)] = px[..., :4]
    if channels < 3:
        rgba[..., 1:3] = rgba[..., :1]
    if not image.is_float and image.colorspace_settings.name == "sRGB":
        rgba[..., :3] = srgb_to_linear(rgba[..., :3])
    digest = hashlib.blake2b(rgba.tobytes(), digest_size=16).hexdigest()
    return np.ascontiguousarray(rgba), digest
