"""What the export produces: plain values and numpy arrays that :mod:`.build` hands to the core."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np


class ExportError(Exception):
    """A scene Celbound cannot render; the message is shown to the user."""


class ExportCancelled(Exception):
    """The user cancelled the render (Esc) while the scene was being exported."""


@dataclass
class MeshData:
    """Triangles over per-corner vertices (a vertex per face corner, so split/custom normals survive)."""

    key: str  # a digest of the content: equal keys mean equal arrays
    positions: np.ndarray  # (N, 3) float32
    triangles: np.ndarray  # (M, 3) int32
    normals: np.ndarray  # (N, 3) float32
    uvs: np.ndarray | None  # (N, 2) float32
    material_indices: np.ndarray  # (M,) int32, material slots
    colors: np.ndarray | None = None  # (N, 3) float32 linear vertex colours, per corner
    tangents: np.ndarray | None = None  # (N, 4) float32 tangent and bitangent sign per corner (normal maps)
    notes: tuple[str, ...] = ()  # what the export repaired (non-finite attributes), for the objects' warnings


@dataclass
class InstanceData:
    mesh: str  # MeshData.key
    transform: np.ndarray  # (4, 4) float64, row-major like matrix_world
    materials: list[int]  # slot -> index into SceneDescription.materials
    name: str
    casts_shadows: bool = True
    outline: bool = True
    outline_width: float = 0.0  # 0: the settings' width
    outline_color: tuple[float, float, float] | None = None  # None: the settings' colour
    holdout: bool = False  # a holdout object or in a holdout collection: alpha 0 where it is seen
    camera_visible: bool = True  # Visible To › Camera: off, camera rays pass through it (it still shadows)

    def options(self) -> tuple[object, ...]:
        return (
            self.casts_shadows,
            self.outline,
            self.outline_width,
            self.outline_color,
            self.holdout,
            self.camera_visible,
        )


@functools.cache
def material_defaults() -> dict[str, Any]:
    """The core's material defaults (material.hpp, through ``celbound.material_defaults``); read on first use,
    so that the add-on registers without the core and reports it missing at render time."""
    import celbound

    return celbound.material_defaults()


def _core_default(name: str) -> Any:
    return field(default_factory=lambda: material_defaults()[name])


@dataclass
class MaterialData:
    """A material as the core's ``Scene.add_material`` takes it; unset fields are the core's defaults."""

    name: str
    base_color: tuple[float, float, float]
    shade_color: tuple[float, float, float] | None
    bands: int = _core_default("bands")
    thresholds: list[float] | None = None
    band_colors: list[tuple[float, float, float]] | None = None  # a colour a band (a toon Color Ramp's)
    texture: np.ndarray | None = None  # (H, W, 4) float32 linear, top row first
    texture_key: str = ""
    texture_interpolation: str = "linear"  # the Image Texture node's: "linear" or "closest"
    texture_extension: str = "repeat"  # "repeat", "extend" or "clip"
    # The Mapping node(s) between the UV map and the Image Texture node, as a 2 x 3 affine map of (u, v, 1);
    # None: the UV map as it is.
    texture_transform: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    outline: bool = _core_default("outline")
    outline_width: float = _core_default("outline_width")
    outline_color: tuple[float, float, float] | None = None
    softness: float = _core_default("softness")
    specular_size: float = _core_default("specular_size")  # radians; 0: no specular band
    specular_threshold: float = _core_default("specular_threshold")
    specular_color: tuple[float, float, float] = _core_default("specular_color")
    rim_width: float = _core_default("rim_width")  # 0: no rim band
    rim_color: tuple[float, float, float] = _core_default("rim_color")
    rim_facing_light: bool = _core_default("rim_facing_light")
    emission_color: tuple[float, float, float] = _core_default("emission_color")
    emission_strength: float = _core_default("emission_strength")
    # An emissive map (H, W, 3) multiplying the emission, read as the texture is; its key stands for it as
    # texture_key for texture (not a core argument).
    emission_texture: np.ndarray | None = None
    emission_texture_key: str = ""
    # A tangent-space normal map (H, W, 3), read as the texture is (the mesh carries the tangents), and its
    # strength; its key stands for it as texture_key for texture (not a core argument).
    normal_texture: np.ndarray | None = None
    normal_texture_key: str = ""
    normal_strength: float = _core_default("normal_strength")
    normal_strength_world: bool = _core_default("normal_strength_world")
    receives_shadows: bool = _core_default("receives_shadows")
    hull: bool = _core_default("hull")
    hull_width: float = _core_default("hull_width")  # world units, or pixels with hull_width_pixels
    hull_width_pixels: bool = _core_default("hull_width_pixels")
    hull_color: tuple[float, float, float] = _core_default("hull_color")
    # Transparency (the Principled BSDF's Alpha times the texture's alpha): "opaque", "clip", "hashed" or
    # "blend", and the clip threshold (also Blend's shadows').
    alpha: float = _core_default("alpha")
    alpha_mode: str = _core_default("alpha_mode")
    alpha_threshold: float = _core_default("alpha_threshold")
    backface_culling: bool = _core_default(
        "backface_culling"
    )  # Blender's Backface Culling (camera and shadows)
    # What the export had to change (an alpha out of range, a second image on Alpha), for the render's report.
    # Not a core argument.
    warning: str | None = None
    # The colour attribute Base Color reads (a Color Attribute / Attribute node; "" the mesh's render colour),
    # or None. Not a core argument: the mesh carries the colours.
    vertex_color: str | None = None
    # The Object Info values (color_nodes.ObjectInfo's fields) its nodes read: it is exported once per object
    # that differs in them. Not a core argument.
    object_fields: tuple[str, ...] = ()
    # What the mesh's colours for it go through (a .color_nodes.Expr over them), or None. Not a core argument.
    vertex_color_chain: Any = None
    # The UV map the texture reads (a UV Map node's), or None for the mesh's render UV map. Not a core
    # argument: the mesh carries the UVs.
    uv_map: str | None = None
    # Its Surface is a Holdout shader: the objects whose every slot holds it are holdouts
    # (InstanceData.holdout, alpha 0 where they are seen). Not a core argument.
    holdout: bool = False

    def core_kwargs(self) -> dict[str, object]:
        """The keyword arguments of the core's ``Scene.add_material``: every field but the name and key."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in _NOT_CORE}

    def look(self) -> tuple[object, ...]:
        """Everything but the name and the texture's pixels (its key stands for them)."""
        return tuple(
            getattr(self, f.name)
            for f in fields(self)
            if f.name not in ("name", "texture", "emission_texture", "normal_texture")
        )


_NOT_CORE = (
    "name",
    "texture_key",
    "emission_texture_key",
    "normal_texture_key",
    "vertex_color",
    "vertex_color_chain",
    "uv_map",
    "warning",
    "object_fields",
    "holdout",
)


@dataclass
class LightData:
    type: str  # "sun", "point", "spot", "area"
    transform: np.ndarray
    energy: float
    color: tuple[float, float, float]
    params: dict[str, object] = field(default_factory=dict)
    cast_shadows: bool = True


@dataclass
class WorldData:
    color: tuple[float, float, float] = (0.05, 0.05, 0.05)
    strength: float = 1.0
    transparent: bool = False
    warning: str | None = None  # a node set-up the export does not follow


@dataclass
class VolumeData:
    """An Irradiance Volume: a world box and its probe counts (the indirect cache's grid there)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    resolution: tuple[int, int, int]


@dataclass
class CameraData:
    view: np.ndarray  # world -> camera (4, 4)
    projection: np.ndarray  # camera -> clip (4, 4), OpenGL style, from calc_matrix_camera


@dataclass
class SceneDescription:
    meshes: dict[str, MeshData]
    instances: list[InstanceData]
    materials: list[MaterialData]
    lights: list[LightData]
    world: WorldData
    camera: CameraData
    volumes: list[VolumeData] = field(default_factory=list)
    # Said once per render in Blender's report (engine.report WARNING): skipped objects, what is not drawn.
    warnings: list[str] = field(default_factory=list)
    settings: Any = None  # the core's RenderSettings for the view (export.settings.render_settings)
    settings_key: str = ""  # export.settings.settings_key of them
