"""Materials: ``material.celbound`` plus the Principled/Diffuse BSDF base colour and its image texture, and
the Principled BSDF's Alpha (a value or an Image Texture's Alpha output) with Blender's blend mode."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import compat
from . import color_nodes, colorspace, image_sequence
from .description import ExportError, MaterialData, material_defaults
from .node_tree import (
    active_surface,
    feeding_node,
    holdout_surface,
    linked_surfaces,
    linked_volume,
    surface_shaders,
    through_reroutes,
    unrendered_relief,
    volume_only,
)
from .texture_coordinates import texture_coordinates
from .toon_ramp import ToonRamp, toon_ramp


def default_material() -> MaterialData:
    """The material of slots without one: the core's default colours."""
    return MaterialData(name="(none)", base_color=material_defaults()["base_color"], shade_color=None)


# (an image, the ImageUser of the node that reads it: the frame of a sequence) -> (pixels, key) or None
Textures = Callable[[Any, Any], "tuple[np.ndarray, str] | None"]

# What Blender draws for an image without pixels (a missing file): magenta.
MISSING_TEXTURE = (np.array([[[1.0, 0.0, 1.0, 1.0]]], dtype=np.float32), "missing")


class MaterialTable:
    """Blender materials in first-use order; ``index`` gives a material's place in :attr:`materials`.
    ``export``: a material's export (the sync's :meth:`.ids.IdMap.material`, which keeps them across syncs).
    A material whose nodes read an Object Info node is exported once per object it shows on (by its
    :class:`.color_nodes.ObjectInfo`, of the fields it reads), the others once."""

    def __init__(self, export: Callable[[Any, Any], MaterialData] | None = None) -> None:
        self.materials: list[MaterialData] = []
        self._index: dict[Any, int] = {}
        self._exported: dict[Any, MaterialData] = {}
        self._export = export or export_material

    def _plain(self, material: Any) -> MaterialData:
        """The material's export for the defaults of Object Info (the only one, unless it reads them)."""
        key = 0 if material is None else material.as_pointer()
        if key not in self._exported:
            self._exported[key] = default_material() if material is None else self._export(material, None)
        return self._exported[key]

    def object_fields(self, material: Any) -> tuple[str, ...]:
        """What the material reads of its object's Object Info (none: one export for every object)."""
        return self._plain(material).object_fields

    def key(self, material: Any, info: color_nodes.ObjectInfo | None) -> Any:
        """Which export of the material the object of ``info`` gets: equal keys, one export."""
        key = 0 if material is None else material.as_pointer()
        fields = self._plain(material).object_fields
        return (key, info.only(fields)) if info is not None and fields else key

    def data(self, material: Any, info: color_nodes.ObjectInfo | None = None) -> MaterialData:
        """The export of a material (for the object of ``info``), without numbering it."""
        key = self.key(material, info)
        if key not in self._exported:  # a variant: the object's values of what the material reads
            self._exported[key] = self._export(material, key[1])
        return self._exported[key]

    def index(self, material: Any, info: color_nodes.ObjectInfo | None = None) -> int:
        key = self.key(material, info)
        if key not in self._index:
            self._index[key] = len(self.materials)
            self.materials.append(self.data(material, info))
        return self._index[key]


def export_material(
    material: Any, info: color_nodes.ObjectInfo | None = None, textures: Textures | None = None
) -> MaterialData:
    """``info``: the object whose Object Info nodes the chains read (None: the defaults; the export's
    ``object_fields`` then says which of its values matter: only for materials without textures, whose pixels every
    per-object variant would otherwise hold). ``textures``: an image's pixels (the sync's
    :meth:`.ids.IdMap.texture` keeps them by image)."""
    with color_nodes.for_object(info) as context:
        data = _export_material(material, textures)
    # Per object only without textures: each variant would hold (and the core copy) its own pixels.
    maps = (data.texture, data.emission_texture, data.normal_texture, data.vertex_color_chain)
    textured = any(x is not None for x in maps)
    data.object_fields = () if textured else tuple(sorted(context.read))
    if context.read and textured:
        _warn(
            data,
            "its Object Info gives every object the defaults (white, Random 0): "
            "a textured material is not exported per object",
        )
    return data


def _export_material(material: Any, textures: Textures | None) -> MaterialData:
    settings = material.celbound
    ramp = toon_ramp(material)
    node_emits, glow, clear_weight = False, None, 0.0
    if ramp is None:
        source = _bsdf_color(material)
    else:  # the ramp's colours are the bands'; the shaded BSDF's colour only moves its factor
        source = BaseColor(ramp.colors[-1], ramp.image_node)
    node_color, image_node, vertex_color = source.color, source.image_node, source.vertex_color
    image = image_node.image if image_node is not None else None
    if image is not None and not settings.use_texture and source.chain is not None:
        node_color = tuple(
            float(c) for c in color_nodes.bake(source.chain, np.ones((1, 4), np.float32))[0, :3]
        )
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
        backface_culling=bool(getattr(material, "use_backface_culling", False)),
    )
    if source.problem is not None and not settings.use_custom_lit_color:
        _warn(data, source.problem)
    if ramp is not None:
        _set_toon_ramp(data, ramp, settings)
    elif data.emission_strength <= 0.0:  # the panel's emission is off: the node tree's, if any
        emission = node_emission(material)
        glow = emission.glow
        if emission.color is not None:
            data.emission_color, data.emission_strength = emission.color, 1.0
            node_emits, clear_weight = True, emission.clear
            if not emission.has_bsdf:  # an Emission shader alone: the surface is its glow, not a lit band
                data.base_color, data.shade_color = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if settings.band_mode == "COUNT":
        data.bands = int(settings.bands)
    elif settings.band_mode == "THRESHOLDS":
        data.thresholds = parse_thresholds(settings.thresholds, material.name)
    if image is not None and settings.use_texture:
        texture = _texels(data, image, image_node.image_user, textures)
        if texture is None:
            texture = MISSING_TEXTURE
            _warn(data, f"{_unread_image(image)}: drawn magenta, as Blender does")
        else:
            if getattr(image, "source", "FILE") == "TILED":
                _warn(data, f"image {image.name!r} is a UDIM image: only its first tile is used")
            texture = _as_color_output(texture, image_node)
            if source.chain is not None:
                texture = color_nodes.baked_texture(source.chain, texture)
        data.texture, data.texture_key = texture
        data.texture_interpolation, data.texture_extension = texture_sampling(image_node)
        _set_coordinates(data, image_node)
    coordinates = image_node if data.texture is not None else None  # the Image Texture the textures follow
    if glow is not None:
        _set_emission_texture(data, glow, textures, coordinates)
        if coordinates is None and data.emission_texture is not None:
            coordinates = glow.image_node
    data.vertex_color = vertex_color
    data.vertex_color_chain = source.vertex_chain.expr if source.vertex_chain is not None else None
    clear = export_alpha(
        material, data, image_node if image is not None and settings.use_texture else None, textures
    )
    see_through = clear > 0.0 or _has_texture_alpha(data)
    if node_emits and see_through and 0.0 < clear_weight < 1.0:
        # The emission's weight in the mix already leaves out the Transparent BSDF's share, and blending
        # multiplies the surface's colour by its alpha again: glow adds, as in Cycles, through the clear
        # part. Both shares are weighed alike (a linked factor as 0.5), so an emission mixed with a
        # Transparent BSDF by an image's alpha glows at full strength where the alpha is 1.
        data.emission_color = tuple(c / (1.0 - clear_weight) for c in data.emission_color)
    tree = compat.material_node_tree(material)
    if ramp is None and tree is not None and any(n.type == "SHADERTORGB" for n in tree.nodes):
        _warn(
            data, "its Shader to RGB set-up is not one Celbound follows (the BSDF's colour is banded instead)"
        )
    _set_holdout(data, tree)
    _finite_colors(data)
    bsdf = _surface_bsdf(tree) if tree is not None else None
    if ramp is None:
        looks = _unrendered_looks(bsdf)
        if looks:
            _warn(
                data,
                f"its {', '.join(looks)} {'is' if len(looks) == 1 else 'are'} not rendered (diffuse toon shading)",
            )
    if tree is not None and linked_volume(tree) and not volume_only(tree):
        _warn(data, "its Volume shader is not rendered (only its surface is)")
    followed = _set_normal_map(data, bsdf, textures, coordinates)
    relief = unrendered_relief(tree, followed) if tree is not None else []
    if relief:
        verb = "is" if len(relief) == 1 else "are"
        _warn(data, f"{' and '.join(relief)} {verb} not rendered: the mesh's own normals shade it")
    return data


_COLORS = (
    "base_color",
    "shade_color",
    "specular_color",
    "rim_color",
    "emission_color",
    "outline_color",
    "hull_color",
)


def _set_holdout(data: MaterialData, tree: Any) -> None:
    """A Holdout shader (Cycles: a hole, alpha 0, in the image): the material is marked for the object export,
    which holds out the objects all of whose slots hold it; its own colours are black (RGB 0, as Cycles'
    hole), what faces of it show on an object with other materials. A Holdout mixed with other shaders is
    not followed (named in the report)."""
    held = holdout_surface(tree) if tree is not None else ""
    if held == "all":
        data.holdout = True
        data.base_color = data.shade_color = (0.0, 0.0, 0.0)
        data.band_colors = None
        data.emission_strength = data.specular_size = data.rim_width = 0.0
        data.texture = data.emission_texture = None
    elif held == "some":
        _warn(data, "its Holdout shader is mixed with other shaders: not followed (the others are drawn)")


def _finite_colors(data: MaterialData) -> None:
    """Colours the core cannot take (NaN, infinite or negative channels, which a script or a driver can set)
    as 0 there, and said, instead of failing the render."""
    for name in _COLORS:
        value = getattr(data, name)
        if value is not None and nonnegative(value) != tuple(value):
            setattr(data, name, nonnegative(value))
            _warn(
                data, f"its {name.replace('_', ' ')} {tuple(value)} is not finite and non-negative: 0 there"
            )
    if data.band_colors and any(nonnegative(rgb) != tuple(rgb) for rgb in data.band_colors):
        data.band_colors = [nonnegative(rgb) for rgb in data.band_colors]
        _warn(data, "its band colours are not all finite and non-negative: 0 there")
    if nonnegative((data.emission_strength,)) != (data.emission_strength,):
        _warn(data, f"its emission strength {data.emission_strength!r} is not finite and non-negative: 0")
        data.emission_strength = 0.0


def nonnegative(values: Any) -> tuple[float, ...]:
    """Each value as it is where it is finite and non-negative, else 0."""
    return tuple(float(c) if math.isfinite(c) and c >= 0.0 else 0.0 for c in values)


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


def _texels(
    data: MaterialData, image: Any, user: Any, textures: Textures | None
) -> tuple[np.ndarray, str] | None:
    """An image's pixels and key for ``data`` (from the sync's ``textures``, else image_pixels), its NaN or
    infinite texels (an EXR bake's, a paint-over's) 0, with a warning: Cycles renders past them."""
    found = (textures or image_pixels)(image, user)
    if found is not None and not image.is_float:
        problem = colorspace.note(image.colorspace_settings.name)
        if problem is not None and (
            data.warning is None or f"image {image.name!r}: {problem}" not in data.warning
        ):
            _warn(data, f"image {image.name!r}: {problem}")
    if found is None or bool(np.all(np.isfinite(found[0]))):
        return found
    pixels, key = found
    bad = ~np.isfinite(pixels)
    count, total = int(bad.any(axis=-1).sum()), pixels.shape[0] * pixels.shape[1]
    _warn(data, f"image {image.name!r}: {count} of its {total} texels are not finite: 0 there")
    return np.where(bad, np.float32(0.0), pixels).astype(np.float32), f"{key}:finite"


def _as_color_output(found: tuple[np.ndarray, str], node: Any) -> tuple[np.ndarray, str]:
    """An Image Texture's texels (and key) as its Color output gives them. Blender holds a byte image's
    pixels with straight alpha and a float image's associated (premultiplied), whichever its Alpha mode
    says the file holds (it converts on loading); Cycles keeps every image associated (a byte image's values
    multiplied by alpha in their encoding) and gives the colour unassociated only to a node tree that reads
    the Alpha output. So a byte image whose Alpha is not linked gives colour × alpha (a transparent texel is
    black, whatever RGB the file keeps under it), and a float image whose Alpha is linked gives colour ÷
    alpha (where the alpha is neither 0 nor 1). The others keep their texels, as do Channel Packed, alpha-less
    and Non-Color images."""
    texels, key = found
    image = node.image
    alpha_used = any(s.is_linked for s in node.outputs if s.name == "Alpha")
    if (
        getattr(image, "alpha_mode", "STRAIGHT") not in ("STRAIGHT", "PREMUL")
        or alpha_used != bool(image.is_float)
        or compat.colorspace_name(image.colorspace_settings.name) == "Non-Color"
        or bool(np.all(texels[..., 3] == 1.0))
    ):
        return found
    rgba = texels.copy()
    alpha = rgba[..., 3:]
    if image.is_float:  # scene linear, associated: divided where the alpha is partial
        partial = (alpha > 0.0) & (alpha < 1.0)
        rgba[..., :3] /= np.where(partial, alpha, np.float32(1.0))
        return rgba, f"{key}:unassociated"
    rgba[..., :3] = colorspace.byte_associated(rgba[..., :3], alpha, image.colorspace_settings.name)
    return rgba, f"{key}:associated"


def _warn(data: MaterialData, problem: str) -> None:
    """Adds what the export had to change or leave out to the material's warning (one line, its name once)."""
    data.warning = (
        f"material {data.name!r}: {problem}" if data.warning is None else f"{data.warning}; {problem}"
    )


def _set_coordinates(data: MaterialData, image_node: Any) -> None:
    """The texture's coordinates (:func:`texture_coordinates`) into data, and what was not followed into its
    warning."""
    data.texture_transform, data.uv_map, problem = texture_coordinates(image_node)
    if problem is not None:
        _warn(data, problem)


def export_alpha(
    material: Any, data: MaterialData, color_node: Any, textures: Textures | None = None
) -> float:
    """Sets data's alpha, alpha mode and threshold from the BSDF's Alpha input and the material's blend mode
    (compat.material_alpha_mode): Opaque, Clip and Blend as they are; Hashed, and 4.2+ Dithered with an alpha
    that is not 0 or 1 everywhere, as Blend (their converged look).

    The alpha is the BSDF's Alpha times 1 − the share of the Transparent BSDFs mixed into the surface (Mix
    and Add Shaders, :func:`_clear_share`), both evaluated as :mod:`.color_nodes` evaluates colours: a
    constant is the material's alpha; one that varies over an Image Texture is baked into the texture's alpha
    (the Base Color image's texture, or an Alpha-only texture, white RGB, where Base Color has no image), so
    an image's Alpha output plugged in directly, through Math nodes or into a Mix Shader's factor all work.
    Where nothing varies, the texture's alpha is set to 1. A chain the evaluation does not follow counts as
    1 (a Mix Shader's factor as 0.5), and says so. A material with only a Volume shader (nothing in
    Surface) is clipped away everywhere, as Cycles renders no surface for it. Returns the Transparent BSDFs'
    share where it is constant (0 where it varies; 1 for a volume-only material)."""
    tree = compat.material_node_tree(material)
    if tree is not None and volume_only(tree):  # no surface: camera, shadow and bounce rays pass through
        data.alpha, data.alpha_mode, data.alpha_threshold = 0.0, "clip", 0.5
        return 1.0
    bsdf = _surface_bsdf(tree) if tree is not None else None
    socket = bsdf.inputs.get("Alpha") if bsdf is not None else None
    problems: list[str] = []
    own = color_nodes.value_chain(1.0)
    if socket is not None:
        try:
            own = color_nodes.compile_alpha(socket)
        except color_nodes.NotFollowed as not_followed:
            problems.append(
                f"its Alpha comes through a node Celbound does not follow ({not_followed}): alpha 1"
            )
    clear, tinted = _clear_share(tree) if tree is not None else (color_nodes.value_chain(0.0), False)
    if tinted:
        problems.append("its Transparent BSDF's colour is not followed (white: it lets all light through)")
    try:
        chain = color_nodes.product_with_complement(own, clear)
    except color_nodes.NotFollowed as not_followed:  # the Alpha and the Mix Shader read two images
        problems.append(
            f"its Alpha and its Mix Shader's factor read {not_followed}: the factor counts as 0.5"
        )
        chain = color_nodes.product_with_complement(own, color_nodes.value_chain(0.5))
    alpha, alpha_node = 1.0, None
    if chain.image_node is None:
        alpha = float(color_nodes.evaluate(chain.expr, None))
    else:
        alpha_node = chain.image_node
    if not math.isfinite(alpha) or not 0.0 <= alpha <= 1.0:
        problems.append(
            f"alpha {alpha!r} is not in [0, 1] (taken as {1.0 if not math.isfinite(alpha) else min(1.0, max(0.0, alpha))})"
        )
        alpha = 1.0 if not math.isfinite(alpha) else min(1.0, max(0.0, alpha))
    mode, threshold = compat.material_alpha_mode(material)
    if not math.isfinite(threshold) or not 0.0 <= threshold <= 1.0:
        problems.append(f"alpha threshold {threshold!r} is not in [0, 1] (0.5 used)")
        threshold = 0.5
    key = color_nodes.image_key
    if alpha_node is not None and color_node is not None and key(alpha_node) != key(color_node):
        problems.append(
            "its Alpha and Base Color use different images (the Base Color image's alpha is used)"
        )
        alpha_node, chain = color_node, color_nodes.ColorChain.alpha_of(color_node)
    if alpha_node is not None:
        _set_texture_alpha(data, chain, textures)
    elif _has_texture_alpha(data):
        rgba = data.texture.copy()
        rgba[..., 3] = 1.0
        data.texture, data.texture_key = rgba, data.texture_key + ":rgb"
    has_texture_alpha = _has_texture_alpha(data)
    if alpha >= 1.0 and not has_texture_alpha:
        mode = "opaque"  # nothing to let through: the fast path
    elif mode == "dithered":  # 4.2+: clip where alpha is binary, else what dithering converges to
        binary = alpha in (0.0, 1.0) and (
            not has_texture_alpha or bool(np.all(np.isin(data.texture[..., 3], (0.0, 1.0))))
        )
        mode, threshold = ("clip", 0.5) if binary else ("blend", threshold)
    elif mode == "hashed":
        # EEVEE's hashed (and 4.2+ dithered) transparency converges over its samples to the blended look,
        # which Cycles renders too; one sample a pixel of the core's hashed mode would leave noise, and a line
        # around every hole of it.
        mode = "blend"
    data.alpha, data.alpha_mode, data.alpha_threshold = alpha, mode, threshold
    if problems:
        _warn(data, "; ".join(problems))
    return float(color_nodes.evaluate(clear.expr, None)) if clear.image_node is None else 0.0


def _has_texture_alpha(data: MaterialData) -> bool:
    """Whether the material's texture has an alpha other than 1 somewhere."""
    return data.texture is not None and bool(np.any(data.texture[..., 3] != 1.0))


def _set_texture_alpha(data: MaterialData, chain: color_nodes.ColorChain, textures: Textures | None) -> None:
    """The texture's alpha channel from ``chain``, which varies over an image: the Base Color texture's
    (the same image), or a white Alpha-only texture of that image."""
    node = chain.image_node
    if chain.is_plain and data.texture is not None:
        return  # the Base Color texture carries its image's alpha already
    found = _texels(data, node.image, node.image_user, textures)
    if found is None:
        return
    texels, digest = found
    values = np.clip(np.nan_to_num(color_nodes.evaluate(chain.expr, texels), nan=1.0), 0.0, 1.0)
    suffix = "" if chain.is_plain else chain.key()
    if data.texture is None:
        rgba = np.ones_like(texels)
        rgba[..., 3] = values
        data.texture, data.texture_key = rgba, f"{digest}:alpha{suffix}"
        data.texture_interpolation, data.texture_extension = texture_sampling(node)
        _set_coordinates(data, node)
    else:
        rgba = data.texture.copy()
        rgba[..., 3] = values
        data.texture, data.texture_key = rgba, f"{data.texture_key}:alpha{suffix}"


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
    if not values:
        raise ExportError(f"material {name!r}: thresholds are empty (give at least one number)")
    # As the core holds them: float32 (1e40 is finite in Python, not there; 0.1 and 0.1 + 1e-12 are equal).
    with np.errstate(over="ignore"):
        held = np.asarray(values, dtype=np.float32)
    if not np.all(np.isfinite(held)):
        raise ExportError(
            f"material {name!r}: thresholds must be finite numbers within ±3.4e38, got {text!r}"
        )
    if np.any(held[1:] <= held[:-1]):
        raise ExportError(f"material {name!r}: thresholds must be ascending, got {text!r}")
    return values


@dataclass
class BaseColor:
    """Where a material's lit colour comes from: a colour, times an Image Texture's pixels (or those pixels
    put through ``chain``, :mod:`.color_nodes`) and a vertex colour layer ("" the mesh's render colour);
    ``problem``: what was not followed."""

    color: tuple[float, float, float]
    image_node: Any = None
    vertex_color: str | None = None
    problem: str | None = None
    chain: color_nodes.ColorChain | None = None  # what the image's texels go through
    vertex_chain: color_nodes.ColorChain | None = None  # what the colour attribute's colours go through


# A material whose Material Output has a Volume shader and nothing in Surface (a fog box around the scene).
VOLUME_ONLY = (
    "it has only a Volume shader (nothing in its Material Output's Surface): its surface is transparent, as "
    "in Cycles, and the volume is not rendered"
)


def _bsdf_color(material: Any) -> BaseColor:
    """The base colour of the first BSDF reached from the material output, else of any BSDF in the tree,
    else the viewport colour ``diffuse_color``.

    A linked Base Color is evaluated as Cycles would (:func:`.color_nodes.compile_color`): constants fold to
    the colour, and an Image Texture or a Color Attribute (legacy Vertex Color, or Attribute) node put
    through colour nodes is baked into the texture or goes with the mesh's colours. A chain that reads an
    image and an attribute may be MixRGB / Mix (colour) nodes in Multiply mode over them and colours (their
    factor taken as 1; :func:`_color_sources`). A link through any other node leaves the socket's own
    colour, and says so. A node tree whose Material Outputs have nothing in Surface is black, as Cycles
    renders it; one with only a Volume linked has no surface (:data:`VOLUME_ONLY`)."""
    tree = compat.material_node_tree(material)
    if tree is not None:
        if volume_only(tree):
            return BaseColor((0.0, 0.0, 0.0), problem=VOLUME_ONLY)
        if next(linked_surfaces(tree), None) is None:
            return BaseColor(
                (0.0, 0.0, 0.0),
                problem="nothing is linked to its Material Output's Surface: black, as in Cycles",
            )
        try:
            mix = _diffuse_mix(tree)
        except color_nodes.NotFollowed as not_followed:  # the BSDF of the largest weight instead
            found = _bsdf_node_color(tree)
            if found is not None:
                why = f"its diffuse BSDFs' mix is not followed ({not_followed}): the one of the largest weight is shaded"
                found.problem = "; ".join(p for p in (why, found.problem) if p)
                return found
        else:
            found = _from_chain(mix) if mix is not None else _bsdf_node_color(tree)
            if found is not None:
                return found
        groups = sorted(
            {
                node.name
                for s in linked_surfaces(tree)
                for node, _ in surface_shaders(s)
                if node.type == "GROUP"
            }
        )
        if groups:
            names = ", ".join(repr(g) for g in groups)
            return BaseColor(
                tuple(material.diffuse_color)[:3],
                problem=f"its surface comes from node group {names}, whose shaders are not followed: "
                "its viewport colour is used",
            )
    return BaseColor(tuple(material.diffuse_color)[:3])


def _bsdf_node_color(tree: Any) -> BaseColor | None:
    """The colour of the BSDF the toon shading takes (:func:`_surface_bsdf`), or None without one."""
    bsdf = _surface_bsdf(tree)
    if bsdf is None:
        return None
    socket = bsdf.inputs[compat.BSDF_COLOR_SOCKETS[bsdf.type]]
    if not socket.is_linked:
        return BaseColor(tuple(socket.default_value)[:3])
    try:
        return _from_chain(color_nodes.compile_color(socket))
    except color_nodes.NotFollowed as not_followed:
        link = socket.links[0]
        found = _color_sources(link.from_node, link.from_socket)
        if found is not None:
            return BaseColor(*found)
        problem = (
            f"its {socket.name} is linked through a node Celbound does not follow ({not_followed}): "
            "the socket's own colour is used"
        )
        return BaseColor(tuple(socket.default_value)[:3], problem=problem)


def _from_chain(chain: color_nodes.ColorChain) -> BaseColor:
    """A compiled colour as the material takes it: a constant colour, or white times the image's texels or
    the attribute's colours (through the chain, unless it is the source as it is)."""
    if chain.expr.constant:
        return BaseColor(tuple(float(x) for x in color_nodes.bake(chain, None)))
    baked = None if chain.is_plain else chain
    if chain.attribute is not None:
        return BaseColor((1.0, 1.0, 1.0), vertex_color=chain.attribute, vertex_chain=baked)
    return BaseColor((1.0, 1.0, 1.0), chain.image_node, chain=baked)


def _diffuse_mix(tree: Any) -> color_nodes.ColorChain | None:
    """The albedo of a surface whose active output mixes two or more diffuse BSDFs (compat.DIFFUSE_BSDFS)
    through Mix and Add Shaders: Σ wᵢ colourᵢ / s, the weights wᵢ from the Mix Shaders' factors (evaluated,
    clamped to [0, 1], so a mask image mixes texel by texel; an Add Shader's branches each keep theirs). A
    mix of Lambertian BSDFs is the Lambertian BSDF of the mixed albedo, which is what Celbound's diffuse toon
    shading takes. Other shaders in the mix (Glossy, Transparent, Emission) add no albedo and, as where one
    BSDF is mixed with them, do not dim it: s is the diffuse BSDFs' share of the mixes (the larger branch's
    of an Add Shader). None where fewer than two diffuse BSDFs are reached; raises NotFollowed where a
    colour or factor is not followed, or the chains read two images."""
    surface = next(linked_surfaces(tree), None)
    if surface is None or sum(n.type in compat.DIFFUSE_BSDFS for n, _ in surface_shaders(surface)) < 2:
        return None
    found = 0
    none = (color_nodes.ColorChain(color_nodes.const((0.0, 0.0, 0.0), "color")), color_nodes.value_chain(0.0))

    def walk(node: Any, depth: int) -> tuple[color_nodes.ColorChain, color_nodes.ColorChain]:
        nonlocal found
        if node.type in compat.DIFFUSE_BSDFS:
            found += 1
            socket = node.inputs[compat.BSDF_COLOR_SOCKETS[node.type]]
            return color_nodes.compile_color(socket), color_nodes.value_chain(1.0)
        if node.type not in ("MIX_SHADER", "ADD_SHADER") or depth > 16:
            return none
        (color_a, weight_a), (color_b, weight_b) = (
            walk(through_reroutes(s.links[0]).from_node, depth + 1) if s.is_linked else none
            for s in node.inputs[-2:]
        )
        if node.type == "ADD_SHADER":  # albedos add; a branch without a diffuse BSDF dims nothing
            return color_nodes.summed(color_a, color_b), color_nodes.larger(weight_a, weight_b)
        fac = color_nodes.compile_value(node.inputs[0])
        return color_nodes.mixed(fac, color_a, color_b), color_nodes.mixed(fac, weight_a, weight_b)

    color, weight = walk(through_reroutes(surface.links[0]).from_node, 0)
    return color_nodes.normalized(color, weight) if found >= 2 else None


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


@dataclass(frozen=True)
class NodeEmission:
    """What a material's node tree emits (:func:`node_emission`)."""

    color: tuple[float, float, float] | None  # colour × strength, None where nothing emits
    has_bsdf: bool  # a BSDF is reached too
    glow: color_nodes.ColorChain | None  # the glow over an image, or None
    clear: float = 0.0  # the Transparent BSDFs' share of the surface, weighed as the emission is


def node_emission(material: Any) -> NodeEmission:
    """What the shaders reached from the material output emit (:class:`NodeEmission`). Emission shaders
    count their Color × Strength, Principled BSDFs their emission (4.x "Emission Color" × "Emission
    Strength", 3.x "Emission" × "Emission Strength"); Mix Shader branches are weighted by an unlinked factor
    (a linked one counts as 0.5), Add Shader branches add; Transparent BSDFs add their weight to the clear
    share. A colour linked through an Image Texture (and colour nodes: an emissive map) makes the glow a
    chain over that image, the colour returned then white; other linked colours and strengths count by their
    chain's value where that is a constant (RGB, Value, Math, ... nodes), else by their own unlinked value."""
    tree = compat.material_node_tree(material)
    surface = active_surface(tree) if tree is not None else None
    if surface is None:
        return NodeEmission(None, True, None)
    total = np.zeros(3)
    has_bsdf, clear = False, 0.0
    value = color_nodes.socket_value
    mapped: list[tuple[float, color_nodes.ColorChain, Any]] = []  # (weight × strength, chain, socket)
    for node, weight in surface_shaders(surface):
        if node.type == "EMISSION":
            color, strength = node.inputs["Color"], node.inputs["Strength"]
        elif node.type in compat.BSDF_COLOR_SOCKETS:
            has_bsdf = True
            color, strength = compat.principled_emission_sockets(node)
            if color is None or strength is None:
                continue
        elif node.type == "BSDF_TRANSPARENT":  # it lets light through (the alpha)
            clear += weight
            continue
        else:
            has_bsdf = True
            continue
        scale = weight * float(value(strength)[0])
        chain = _compiled(color) if scale != 0.0 and color.is_linked else None
        if chain is not None and chain.image_node is not None:
            mapped.append((scale, chain, color))
        elif chain is not None and chain.expr.constant:
            total += scale * color_nodes.evaluate(chain.expr, None)
        else:  # its own value: unlinked, not followed, or a colour attribute (not a glow map)
            total += scale * _own_color(color)
    glow = None
    if mapped:
        try:
            glow = color_nodes.weighted_sum([(w, c) for w, c, _ in mapped], total)
        except color_nodes.NotFollowed:  # two images: their sockets' own colours
            total += sum(w * _own_color(socket) for w, _, socket in mapped)
    if glow is not None:
        return NodeEmission((1.0, 1.0, 1.0), has_bsdf, glow, clear)
    if not np.any(total > 0.0):
        return NodeEmission(None, has_bsdf, None, clear)
    return NodeEmission(tuple(float(x) for x in total), has_bsdf, None, clear)  # type: ignore[arg-type]


def _own_color(socket: Any) -> np.ndarray:
    return np.asarray(tuple(socket.default_value)[:3], dtype=np.float64)


def _compiled(socket: Any) -> color_nodes.ColorChain | None:
    """The chain into a colour socket, or None where the evaluation does not follow it."""
    try:
        return color_nodes.compile_color(socket)
    except color_nodes.NotFollowed:
        return None


def _set_emission_texture(
    data: MaterialData, glow: color_nodes.ColorChain, textures: Textures | None, base: Any
) -> None:
    """The emissive map: the glow's chain over its image's texels. It is read as the Base Color texture is
    (``base``, its Image Texture node, or None: then through the glow image's own coordinates and sampling),
    and the report says where the two differ."""
    found = _texels(data, glow.image_node.image, glow.image_node.image_user, textures)
    if found is None:
        _warn(data, f"{_unread_image(glow.image_node.image)}: no emission texture")
        return
    pixels, key = color_nodes.baked_texture(glow, _as_color_output(found, glow.image_node))
    data.emission_texture, data.emission_texture_key = np.ascontiguousarray(pixels[..., :3]), key
    if base is None:
        data.texture_interpolation, data.texture_extension = texture_sampling(glow.image_node)
        _set_coordinates(data, glow.image_node)
    elif color_nodes.image_key(base)[1:] != color_nodes.image_key(glow.image_node)[1:]:
        _warn(data, "its emission texture is read through the Base Color texture's coordinates and sampling")


def _set_normal_map(data: MaterialData, bsdf: Any, textures: Textures | None, base: Any) -> Any:
    """The shaded BSDF's (``bsdf``, :func:`_surface_bsdf`) tangent-space Normal Map of an Image Texture into data (its RGB, strength and UV
    map; the mesh then carries that UV map's tangents), and the Normal Map node, or None where its Normal is
    not one (a Bump node, an object- or world-space map, a chain between image and map: the report names
    them). It is read as the material's textures are: through the coordinates and sampling of ``base`` (the
    Image Texture node they follow, or None: then the normal map's own), said where they differ."""
    node = feeding_node(bsdf.inputs["Normal"]) if bsdf is not None and "Normal" in bsdf.inputs else None
    if node is None or node.type != "NORMAL_MAP" or node.space != "TANGENT":
        return None
    strength = node.inputs["Strength"]
    folded = color_nodes.constant_of(strength) if strength.is_linked else None
    value = color_nodes.socket_value(strength, folded)
    data.normal_strength = max(float(value[0]), 0.0)
    data.normal_strength_world = not compat.NORMAL_STRENGTH_IN_TANGENT_SPACE
    color = node.inputs["Color"]
    image_node = feeding_node(color)
    if image_node is None:
        if color.is_linked:
            return None
        # Its own colour bends the whole surface (the default, (0.5, 0.5, 1), does not).
        rgb = np.asarray(tuple(color.default_value)[:3], np.float32)
        if not np.allclose(rgb, (0.5, 0.5, 1.0)):
            data.normal_texture, data.normal_texture_key = (
                rgb.reshape(1, 1, 3),
                f"color:{rgb.tobytes().hex()}",
            )
        return node
    if image_node.type != "TEX_IMAGE" or image_node.image is None:
        return None
    if strength.is_linked and folded is None:
        _warn(data, f"its Normal Map's linked Strength counts as its own value ({float(value[0]):.2f})")
    found = _texels(data, image_node.image, image_node.image_user, textures)
    if found is None:  # Cycles' missing image: magenta, which bends too
        _warn(data, f"its normal map's {_unread_image(image_node.image)}: magenta, as in Cycles")
        found = MISSING_TEXTURE
    data.normal_texture = np.ascontiguousarray(found[0][..., :3])
    data.normal_texture_key = found[1]
    tangent_map = node.uv_map or None  # the UV map whose tangents the map is in (None: the render one)
    if base is None:
        data.texture_interpolation, data.texture_extension = texture_sampling(image_node)
        _set_coordinates(data, image_node)
        data.uv_map = data.uv_map or tangent_map
    elif color_nodes.image_key(base)[1:] != color_nodes.image_key(image_node)[1:]:
        _warn(data, "its normal map is read through the Base Color texture's coordinates and sampling")
    if tangent_map not in (None, data.uv_map):
        _warn(data, f"its Normal Map's tangents come from the UV map its textures read, not {tangent_map!r}")
    return node


def _unrendered_looks(bsdf: Any) -> list[str]:
    """The Principled BSDF's looks that are on (a weight above 0, or linked) and not rendered: Metallic,
    Transmission, Coat, Subsurface, each with its weight."""
    if bsdf is None or bsdf.type != "BSDF_PRINCIPLED":
        return []
    found = []
    for look, names in compat.PRINCIPLED_LOOKS:
        socket = next((bsdf.inputs[n] for n in names if n in bsdf.inputs), None)
        if socket is None:
            continue
        folded = color_nodes.constant_of(socket) if socket.is_linked else None
        if socket.is_linked and folded is None:
            found.append(f"{look} (linked)")
        elif (value := float(color_nodes.socket_value(socket, folded)[0])) > 0.0:
            found.append(f"{look} {value:g}")
    return found


def _surface_bsdf(tree: Any) -> Any:
    """The BSDF whose colour the toon shading takes: of those the active output reaches
    (:func:`_surface_shaders`), a diffuse one (compat.DIFFUSE_BSDFS) before the others (Glossy, Glass, …),
    then the one of the largest weight, the first reached on a tie (Shader 1 before Shader 2). Else any
    BSDF."""
    for surface in linked_surfaces(tree):
        best, best_rank = None, (False, 0.0)
        for node, weight in surface_shaders(surface):
            rank = (node.type in compat.DIFFUSE_BSDFS, weight)
            if node.type in compat.BSDF_COLOR_SOCKETS and weight > 0.0 and rank > best_rank:
                best, best_rank = node, rank
        if best is not None:
            return best
    return next((n for n in tree.nodes if n.type in compat.BSDF_COLOR_SOCKETS), None)


def _clear_share(tree: Any) -> tuple[color_nodes.ColorChain, bool]:
    """(share, tinted) of the Transparent BSDFs that the first linked Surface (the active output's, as for
    :func:`_surface_bsdf`) reaches through Mix and Add Shaders: the share of the surface that lets light
    through (a Mix Shader's factor evaluated and clamped to [0, 1], as Cycles does; one not followed, or one
    reading a second image, counts as 0.5), and whether a Transparent BSDF is coloured (the core's alpha is
    one number)."""
    surface = next(linked_surfaces(tree), None)
    if surface is None:
        return color_nodes.value_chain(0.0), False
    tinted = False

    def share(node: Any, depth: int) -> color_nodes.ColorChain:
        nonlocal tinted
        if node.type == "BSDF_TRANSPARENT":
            tinted |= any(abs(float(c) - 1.0) > 1e-6 for c in node.inputs["Color"].default_value[:3])
            return color_nodes.value_chain(1.0)
        if node.type not in ("MIX_SHADER", "ADD_SHADER") or depth > 16:
            return color_nodes.value_chain(0.0)
        a, b = (
            share(through_reroutes(s.links[0]).from_node, depth + 1)
            if s.is_linked
            else color_nodes.value_chain(0.0)
            for s in node.inputs[-2:]
        )
        if node.type == "ADD_SHADER":
            return color_nodes.summed(a, b)
        try:
            return color_nodes.mixed(color_nodes.compile_alpha(node.inputs[0]), a, b)
        except color_nodes.NotFollowed:
            return color_nodes.mixed(color_nodes.value_chain(0.5), a, b)

    return share(through_reroutes(surface.links[0]).from_node, 0), tinted


def image_key(image: Any) -> tuple:
    """What an image's pixels depend on, unsaved edits aside (``is_dirty``): equal keys, equal pixels."""
    w, h = image.size
    return (
        image.name_full,
        w,
        h,
        image.filepath_raw,
        image.colorspace_settings.name,
        image.is_float,
        bool(image.is_dirty),
    )


def image_pixels(
    image: Any, user: Any = None, scene_frame: int | None = None, cancelled: Any = None
) -> tuple[np.ndarray, str] | None:
    """(H, W, 4) linear float32, top row first (Blender stores the bottom row first), and a digest; None
    where the image has no pixels. Of an image sequence, the frame that ``user`` (the node's ImageUser)
    shows at ``scene_frame`` (default: the scene's current frame; ``cancelled``: see
    image_sequence.frame_pixels); a movie is not read."""
    if image_sequence.is_sequence(image):
        if user is None:
            return None
        if scene_frame is None:
            import bpy

            scene_frame = bpy.context.scene.frame_current
        frame = image_sequence.sequence_frame(user, scene_frame)
        return image_sequence.frame_pixels(image, frame, _file_pixels, cancelled)
    if getattr(image, "source", "FILE") == "MOVIE":
        return None
    return _file_pixels(image)


def _unread_image(image: Any) -> str:
    """What the report says of an image that gave no pixels."""
    source = getattr(image, "source", "FILE")
    if source == "MOVIE":
        return f"image {image.name!r} is a movie: movie textures are not read"
    if source == "SEQUENCE":
        return f"image sequence {image.name!r} has no readable file for this frame"
    return f"image {image.name!r} has no pixels (a missing file?)"


def _file_pixels(image: Any) -> tuple[np.ndarray, str] | None:
    """image_pixels of an image whose pixels Blender holds (a file, packed or generated)."""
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
    if not image.is_float:  # a float image's buffer is scene linear already
        rgba[..., :3] = colorspace.byte_to_linear(rgba[..., :3], image.colorspace_settings.name)
    if getattr(image, "alpha_mode", "STRAIGHT") == "NONE":  # Alpha: None (a generated image keeps its alpha)
        rgba[..., 3] = 1.0
    digest = hashlib.blake2b(rgba.tobytes(), digest_size=16).hexdigest()
    return np.ascontiguousarray(rgba), digest
