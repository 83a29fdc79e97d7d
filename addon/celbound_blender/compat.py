"""Every difference between the Blender versions we support (3.4 to 5.0; tested on 3.4, 4.5 and 5.0) lives here."""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np

VERSION: tuple[int, int, int] = tuple(bpy.app.version)  # type: ignore[assignment]

# The engines whose panels Blender's own UI marks as compatible; we add ourselves next to them.
# EEVEE is "BLENDER_EEVEE_NEXT" in 4.2-4.5 and "BLENDER_EEVEE" before and after.
BUILTIN_ENGINES = ("BLENDER_RENDER", "BLENDER_EEVEE", "BLENDER_EEVEE_NEXT", "BLENDER_WORKBENCH")

# EEVEE's and Workbench's panels that Celbound shows too (where a version has them): the world's and the
# material's Surface (the node tree's inputs: the colour Celbound reads) and Film > Transparent.
EXTRA_PANELS = ("EEVEE_WORLD_PT_surface", "EEVEE_MATERIAL_PT_surface", "RENDER_PT_opengl_film")


def extra_panels() -> list[type]:
    return [p for name in EXTRA_PANELS if isinstance((p := getattr(bpy.types, name, None)), type)]


def write_pass(render_pass: Any, pixels: np.ndarray) -> None:
    """Writes (N, channels) float32 pixels, bottom row first, into a RenderPass. Before 4.1 ``rect`` is a
    (pixels, channels) array and ``foreach_set`` takes rows; from 4.1 on it is flat."""
    pixels = np.ascontiguousarray(pixels, dtype=np.float32).reshape(-1, render_pass.channels)
    if VERSION >= (4, 1, 0):
        render_pass.rect.foreach_set(pixels.ravel())
    else:
        render_pass.rect.foreach_set(pixels)


def prepare_mesh(mesh: Any) -> None:
    """Makes ``loop_triangles`` and the per-corner normals available (computed lazily from 4.1 on)."""
    if VERSION < (4, 1, 0):
        mesh.calc_loop_triangles()
        mesh.calc_normals_split()
    elif hasattr(mesh, "calc_loop_triangles") and len(mesh.loop_triangles) == 0 and len(mesh.polygons):
        mesh.calc_loop_triangles()


def corner_normals(mesh: Any) -> np.ndarray:
    """(loops, 3) float32 shading normals per face corner: smooth, flat (sharp faces/edges) and custom.
    4.1 removed ``calc_normals_split``/``MeshLoop.normal`` for ``Mesh.corner_normals``."""
    out = np.empty(len(mesh.loops) * 3, dtype=np.float32)
    if hasattr(mesh, "corner_normals"):
        mesh.corner_normals.foreach_get("vector", out)
    else:
        mesh.loops.foreach_get("normal", out)
    return out.reshape(-1, 3)


def sharp_edges(mesh: Any) -> np.ndarray | None:
    """(edges,) bool: the edges marked sharp (Mark Sharp, Set Shade Smooth on edges, Smooth by Angle), which
    split the corner normals; None where none is. From 4.1 on they are the boolean "sharp_edge" attribute
    (absent: none), before it ``MeshEdge.use_edge_sharp`` (which 3.x follows under Auto Smooth only)."""
    n = len(mesh.edges)
    if VERSION >= (4, 1, 0):
        attr = mesh.attributes.get("sharp_edge")
        if attr is None or attr.domain != "EDGE" or attr.data_type != "BOOLEAN" or len(attr.data) != n:
            return None
        out = np.empty(n, dtype=bool)
        if n:
            attr.data.foreach_get("value", out)
        return out
    out = np.empty(n, dtype=bool)
    if n:
        mesh.edges.foreach_get("use_edge_sharp", out)
    return out


# Colour spaces of Blender 3.x's OpenColorIO config by the names 4.x gives them (4.x keeps the old names as
# aliases, not in the image's list).
_COLORSPACES_3X = {
    "Linear": "Linear Rec.709",
    "Raw": "Non-Color",
    "XYZ": "Linear CIE-XYZ D65",
    "Linear ACES": "ACES2065-1",
    "Linear ACEScg": "ACEScg",
}


def colorspace_name(name: str) -> str:
    """An image's colour space by its 4.x name (:mod:`.export.colorspace` converts by those)."""
    return _COLORSPACES_3X.get(name, name)


def area_shape(light: Any) -> str:
    """The core's area shape name from Blender's enum ('SQUARE', 'RECTANGLE', 'DISK', 'ELLIPSE')."""
    return str(light.shape).lower()


def light_power(light: Any) -> float:
    """Power (W) or sun strength (W/m²) with the exposure of newer Blenders folded in."""
    return float(light.energy) * 2.0 ** float(getattr(light, "exposure", 0.0))


def light_color(light: Any) -> tuple[float, float, float]:
    """The light's colour; with 4.5's *Temperature* on, times the blackbody colour of its temperature (as
    Cycles multiplies them)."""
    color = tuple(float(c) for c in light.color)
    if getattr(light, "use_temperature", False):
        color = tuple(c * float(t) for c, t in zip(color, light.temperature_color))
    return color  # type: ignore[return-value]


def light_normalized(light: Any) -> bool:
    """Blender 4.x's ``Light.normalize`` (on by default; always on before it existed): the power is spread
    over the light's size, so a bigger light is not brighter."""
    return bool(getattr(light, "normalize", True))


def light_casts_shadows(light: Any) -> bool:
    """Blender's ``Light.use_shadow`` ("Cast Shadow"). 4.0 on, Cycles and EEVEE share it; in 3.x it is on each
    light type (EEVEE's toggle; Cycles had its own ``light.cycles.cast_shadow``, which Celbound ignores)."""
    return bool(getattr(light, "use_shadow", True))


def light_is_portal(light: Any) -> bool:
    """Whether an area light is a Cycles light portal (``light.cycles.is_portal``, 3.4 to 5.0): it guides the
    sampling of the world's light through a window and emits nothing itself."""
    return light.type == "AREA" and bool(getattr(getattr(light, "cycles", None), "is_portal", False))


# Whether Cycles stretches a spot's cone with its object's scale (3.5 on; 3.4's does not, measured).
SPOT_FOLLOWS_SCALE = VERSION >= (3, 5, 0)


def spot_scale(transform: np.ndarray) -> tuple[float, float, float]:
    """The scale a spot's cone follows: the lengths of the light object's X, Y and Z axes in its world
    matrix. Cycles makes a non-uniformly scaled spot's cone elliptical from 3.5 on (its ray divided by the
    scale in the light's frame); 3.4's Cycles ignores the scale (a round cone, measured; 3.4's EEVEE does
    stretch it), so there every spot is exported unscaled, as the reference renders it. A scale uniform to
    float rounding (a rotated object's axes) is exported as none: the round cone, bit for bit."""
    if not SPOT_FOLLOWS_SCALE:
        return (1.0, 1.0, 1.0)
    m = np.asarray(transform, dtype=np.float64)
    scale = tuple(float(np.linalg.norm(m[:3, k])) for k in range(3))
    if min(scale) > 0.0 and max(scale) / min(scale) - 1.0 < 1e-6:
        return (1.0, 1.0, 1.0)
    return scale  # type: ignore[return-value]


# Whether lights have an exposure (4.x), and whether Blender's own panels show the area light's shape and
# size to other engines (``DATA_PT_area``, 3.x).
LIGHT_HAS_EXPOSURE = "exposure" in bpy.types.Light.bl_rna.properties
BLENDER_SHOWS_AREA_SHAPE = hasattr(bpy.types, "DATA_PT_area")


def world_node_tree(world: Any) -> Any:
    """The world's node tree if it uses nodes (5.0 always does and drops ``use_nodes``)."""
    if world is None or world.node_tree is None:
        return None
    if VERSION < (5, 0, 0) and not world.use_nodes:
        return None
    return world.node_tree


def material_node_tree(material: Any) -> Any:
    if material is None or material.node_tree is None:
        return None
    if VERSION < (5, 0, 0) and not material.use_nodes:
        return None
    return material.node_tree


def material_alpha_mode(material: Any) -> tuple[str, float]:
    """(mode, threshold) of a material's transparency: 3.x-4.1 ``blend_method`` OPAQUE / CLIP / HASHED / BLEND
    ("opaque", "clip", "hashed", "blend"); 4.2+ ``surface_render_method`` DITHERED ("dithered": the caller
    picks clip or hashed by whether alpha is binary) / BLENDED ("blend"). The threshold is
    ``alpha_threshold`` (Blender's default 0.5; 4.2+ keeps it for the deprecated blend mode)."""
    threshold = float(getattr(material, "alpha_threshold", 0.5))
    method = getattr(material, "surface_render_method", None)
    if method is not None:
        return ("blend" if method == "BLENDED" else "dithered"), threshold
    mode = {"CLIP": "clip", "HASHED": "hashed", "BLEND": "blend"}.get(
        getattr(material, "blend_method", "OPAQUE"), "opaque"
    )
    return mode, threshold


# Shader node type -> name of its colour socket: the BSDFs whose colour the toon band takes, the diffuse
# ones first (a material's band comes from one of those where it has one), then the others, shaded as
# diffuse toon surfaces too (3.x's Anisotropic and Velvet are 4.x's Glossy and Sheen).
DIFFUSE_BSDFS = ("BSDF_PRINCIPLED", "BSDF_DIFFUSE", "BSDF_TOON", "PRINCIPLED_BSDF")
BSDF_COLOR_SOCKETS = {
    "BSDF_PRINCIPLED": "Base Color",
    "BSDF_DIFFUSE": "Color",
    "BSDF_TOON": "Color",
    "PRINCIPLED_BSDF": "Base Color",
    "BSDF_GLOSSY": "Color",
    "BSDF_ANISOTROPIC": "Color",
    "BSDF_GLASS": "Color",
    "BSDF_REFRACTION": "Color",
    "BSDF_TRANSLUCENT": "Color",
    "BSDF_SHEEN": "Color",
    "BSDF_VELVET": "Color",
    "SUBSURFACE_SCATTERING": "Color",
}


# Cycles applies a tangent-space Normal Map's Strength to the map's components from Blender 4 on (measured
# on 4.5 and 5.0: x·s, y·s, mix(1, z, min(s, 1))); 3.x's mixes the bent and unbent world normals (measured
# on 3.4).
NORMAL_STRENGTH_IN_TANGENT_SPACE = VERSION >= (4, 0, 0)

# A Principled BSDF's looks that Celbound's diffuse toon shading leaves out, by the weight socket that turns
# each on: 4.x names first, then 3.x's.
PRINCIPLED_LOOKS = (
    ("Metallic", ("Metallic",)),
    ("Transmission", ("Transmission Weight", "Transmission")),
    ("Coat", ("Coat Weight", "Clearcoat")),
    ("Subsurface", ("Subsurface Weight", "Subsurface")),
)


def principled_emission_sockets(node: Any) -> tuple[Any, Any]:
    """(colour, strength) inputs of a BSDF's emission: 4.x "Emission Color", 3.x "Emission"; (None, None)
    for BSDFs without emission."""
    color = node.inputs.get("Emission Color") or node.inputs.get("Emission")
    strength = node.inputs.get("Emission Strength")
    if color is None:
        return None, None
    return color, strength if strength is not None else _ONE


class _One:
    default_value = 1.0


_ONE = _One()


def multiply_inputs(node: Any) -> list[Any] | None:
    """The two colour inputs of a MixRGB (legacy, "MIX_RGB") or Mix (3.4+, "MIX", colour data) node in
    Multiply mode, else None."""
    if getattr(node, "blend_type", None) != "MULTIPLY":
        return None
    if node.type == "MIX_RGB":
        return [node.inputs["Color1"], node.inputs["Color2"]]
    if node.type == "MIX" and getattr(node, "data_type", "") == "RGBA":
        colours = [s for s in node.inputs if s.type == "RGBA"]
        return colours[:2] if len(colours) >= 2 else None
    return None


def mix_sockets(node: Any) -> tuple[str, str, Any, Any, Any, bool, bool] | None:
    """(data type "RGBA" or "FLOAT", blend mode, factor, A, B, clamp factor, clamp result) of a MixRGB
    (legacy "MIX_RGB": its factor always clamped) or a Mix node (3.4+ "MIX") mixing colours or floats by one
    factor; None for vector mixes and non-uniform factors."""
    if node.type == "MIX_RGB":
        ins = node.inputs
        return "RGBA", node.blend_type, ins["Fac"], ins["Color1"], ins["Color2"], True, bool(node.use_clamp)
    if node.type != "MIX" or node.data_type not in ("RGBA", "FLOAT"):
        return None
    if node.data_type == "RGBA" and getattr(node, "factor_mode", "UNIFORM") != "UNIFORM":
        return None
    suffix = "Color" if node.data_type == "RGBA" else "Float"
    by_id = {s.identifier: s for s in node.inputs}
    return (
        node.data_type,
        node.blend_type,
        by_id["Factor_Float"],
        by_id[f"A_{suffix}"],
        by_id[f"B_{suffix}"],
        bool(node.clamp_factor),
        bool(node.clamp_result) and node.data_type == "RGBA",
    )


# What an Attribute node reads of each numeric attribute type, as Cycles does: (values per element, the
# property of an element, its type). A single value reads as grey, a 2-D vector as (x, y, 0); integers and
# booleans as numbers. (Types a Blender release lacks never occur in it.)
NUMERIC_ATTRIBUTES: dict[str, tuple[int, str, type]] = {
    "FLOAT_COLOR": (4, "color", np.float32),
    "BYTE_COLOR": (4, "color", np.float32),
    "FLOAT_VECTOR": (3, "vector", np.float32),
    "FLOAT": (1, "value", np.float32),
    "INT": (1, "value", np.int32),
    "INT8": (1, "value", np.int32),
    "BOOLEAN": (1, "value", bool),
    "FLOAT2": (2, "vector", np.float32),
    "INT32_2D": (2, "value", np.int32),
    "INT16_2D": (2, "value", np.int32),
}


def color_attribute(mesh: Any, name: str) -> tuple[Any, str] | None:
    """(attribute, domain 'POINT', 'CORNER' or 'FACE') of a mesh's colour attribute by name ("" the render
    colour, else the active one), through ``color_attributes`` (3.2+) or the legacy per-corner
    ``vertex_colors``. By name, an Attribute node reads any attribute of :data:`NUMERIC_ATTRIBUTES` of the
    point, corner or face domain, as Cycles does. Their ``color`` is linear for byte and float colours alike
    (3.2+); legacy layers hold sRGB bytes."""
    attrs = getattr(mesh, "color_attributes", None)
    if attrs is not None:
        attr = None
        if name:
            attr = attrs.get(name)
            if attr is None:
                other = mesh.attributes.get(name)
                if other is not None and other.data_type in NUMERIC_ATTRIBUTES:
                    attr = other
        elif len(attrs):
            index = getattr(attrs, "render_color_index", -1)
            attr = attrs[index] if 0 <= index < len(attrs) else attrs.active_color
        if attr is None or attr.domain not in ("POINT", "CORNER", "FACE"):
            return None
        return attr, attr.domain
    layers = getattr(mesh, "vertex_colors", None)
    if layers is None or not len(layers):
        return None
    layer = layers.get(name) if name else layers.active
    return (layer, "CORNER_SRGB") if layer is not None else None


def camera_override(engine: Any, scene: Any) -> Any:
    return getattr(engine, "camera_override", None) or scene.camera


def view_layer_name(depsgraph: Any) -> str:
    return depsgraph.view_layer.name


# Irradiance Volume light probes: type "GRID" up to Blender 4.0, "VOLUME" from 4.1 (EEVEE Next).
IRRADIANCE_VOLUME_TYPES = ("GRID", "VOLUME")


def is_irradiance_volume(obj: Any) -> bool:
    return obj.type == "LIGHT_PROBE" and getattr(obj.data, "type", None) in IRRADIANCE_VOLUME_TYPES


def volume_resolution(probe: Any) -> tuple[int, int, int]:
    # grid_resolution_* up to 4.0; resolution_* on 4.1+'s LightProbeVolume.
    prefix = "grid_resolution_" if hasattr(probe, "grid_resolution_x") else "resolution_"
    return tuple(int(getattr(probe, prefix + axis)) for axis in "xyz")


def gpu_float_buffer(pixels: np.ndarray) -> Any:
    """A ``gpu.types.Buffer`` of float32 ``pixels`` (flattened) for ``GPUTexture(data=...)``, without a
    Python list. Fastest first: the Buffer over the array's own memory (3.x and 4.x take an object with the
    buffer protocol and keep a reference: no copy), a new Buffer filled through its buffer protocol, and
    the list as the last resort; :data:`GPU_BUFFER_PATH` says which one ran."""
    import gpu

    global GPU_BUFFER_PATH
    flat = np.ascontiguousarray(pixels, dtype=np.float32).reshape(-1)
    if GPU_BUFFER_PATH in ("", "array"):
        try:
            buffer = gpu.types.Buffer("FLOAT", flat.size, flat)
            GPU_BUFFER_PATH = "array"
            return buffer
        except (TypeError, ValueError, BufferError):
            pass
    if GPU_BUFFER_PATH in ("", "array", "protocol"):
        try:
            buffer = gpu.types.Buffer("FLOAT", flat.size)
            view = np.frombuffer(buffer, dtype=np.float32)  # type: ignore[call-overload]
            if view.size == flat.size and view.flags.writeable:
                view[:] = flat
                GPU_BUFFER_PATH = "protocol"
                return buffer
        except (TypeError, ValueError, BufferError):
            pass
    GPU_BUFFER_PATH = "list"
    return gpu.types.Buffer("FLOAT", flat.size, flat.tolist())


GPU_BUFFER_PATH = ""  # "array", "protocol" or "list" once gpu_float_buffer has run


def tag_view3d_redraw() -> None:
    """Redraws every 3D view (main thread only: the viewport's timer, when a pass is ready)."""
    wm = getattr(bpy.context, "window_manager", None)
    for window in getattr(wm, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def image_shader() -> Any:
    """Blender's built-in shader that draws a texture on 2D positions: "IMAGE" from 3.4 on ("2D_IMAGE", its
    older name, goes away in 4.0)."""
    import gpu

    for name in ("IMAGE", "2D_IMAGE"):
        try:
            return gpu.shader.from_builtin(name)
        except (ValueError, TypeError):
            continue
    raise RuntimeError("no built-in image shader")


def image_quad() -> tuple[Any, Any]:
    """(shader, batch) of the unit square with texture coordinates, made once and drawn scaled to the
    region (gpu_extras' ``draw_texture_2d`` makes a new batch at every call)."""
    from gpu_extras.batch import batch_for_shader

    shader = image_shader()
    coords = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))
    batch = batch_for_shader(shader, "TRI_FAN", {"pos": coords, "texCoord": coords})
    return shader, batch


def upload_texture(texture: Any, pixels: np.ndarray) -> Any:
    """A texture holding ``pixels`` ((H, W, 4) float32, bottom row first). The Python API has no way to
    write into an existing texture, so it is a new ``RGBA16F`` one each time, but always of the region's
    size (the viewport upscales coarse passes first): one texture size, one format, one sampler state, so
    no driver re-specialises its shaders per pass. ``texture`` (the previous one) is dropped after."""
    import gpu

    h, w = pixels.shape[:2]
    return gpu.types.GPUTexture((w, h), format="RGBA16F", data=gpu_float_buffer(pixels))
